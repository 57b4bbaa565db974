"""The runtime as a library: model + runtime in a shared object, driven in-process through cffi
(the route the compiler's Python side and the FMU wrapper take)."""

from __future__ import annotations

import cffi
import numpy as np
import pytest

from hlcrt_build import read_csv

pytestmark = pytest.mark.sundials

CDEF = """
typedef struct { void *ctx; void *begin; void *row; void *end; } hlc_result_sink;
const void *hlc_model_entry(void);
int hlc_model_validate(const void *m, char *err, size_t errlen);
void *hlc_data_new(const void *m);
void hlc_data_free(void *d);
int hlc_set_param(void *d, const char *name, double value, char *err, size_t errlen);
int hlc_output_open(hlc_result_sink *sink, const char *path, const char *signals, char *err,
                    size_t errlen);
int hlc_simulate(void *d, const void *opt, hlc_result_sink *sink, void *stats);
const char *hlc_sundials_version(void);
"""


def test_simulate_in_process(builder, tmp_path):
    so = builder.model_shared("oscillator")
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    lib = ffi.dlopen(str(so))
    assert ffi.string(lib.hlc_sundials_version()).decode() == builder.info["version"]
    model = lib.hlc_model_entry()
    err = ffi.new("char[]", 2048)
    assert lib.hlc_model_validate(model, err, 2048) == 0
    results = []
    for omega in (1.0, 2.0):  # two instances, one after the other, no state shared
        d = lib.hlc_data_new(model)
        assert lib.hlc_set_param(d, b"omega", omega, err, 2048) == 0
        assert lib.hlc_set_param(d, b"bogus", 1.0, err, 2048) == 2
        assert b"no parameter 'bogus'" in ffi.string(err)
        sink = ffi.new("hlc_result_sink *")
        path = tmp_path / f"r{omega}.csv"
        assert lib.hlc_output_open(sink, str(path).encode(), ffi.NULL, err, 2048) == 0
        stats = ffi.new("char[]", 4096)
        assert lib.hlc_simulate(d, ffi.NULL, sink, stats) == 0
        lib.hlc_data_free(d)
        header, data = read_csv(path)
        results.append(data)
    assert results[0].shape == results[1].shape == (1001, 14)
    # s'' = -omega^2 s (damped): the first zero crossing of s comes twice as early for omega = 2
    t = results[0][:, 0]
    first_zero = [t[np.argmax(r[:, 1] < 0)] for r in results]
    assert first_zero[0] == pytest.approx(2 * first_zero[1], rel=1e-2)
