"""The Python API: compile a model once, simulate it in-process many times.

    m = hlc.compile("examples/msl/First.hlm")          # or hlc.api.compile_plan(plan)
    m.parameters                                        # {"J1": 2.0, ...} settable, defaults
    r = m.simulate(stop_time=2, params={"J1": 3.0}, outputs=["inertia1.w"])
    r["time"], r["inertia1.w"]                          # numpy arrays

The model is built through the build cache (`hlc.codegen.build`) into a shared library that
contains the model and the same C runtime as the executable, and is loaded with cffi in ABI
mode (`ffi.dlopen`, no C compiler needed at load time).  `simulate` runs `hlc_simulate` with an
in-memory result sink (runtime/src/sink_memory.c): no subprocess, no files.  Each call uses
its own `hlc_data` instance and cffi releases the GIL during the call, so simulations may run
in parallel threads.
"""

from __future__ import annotations

import difflib
import inspect
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import cffi
import numpy as np

from hlc.codegen import BuildResult, CodegenOptions, build_plan
from hlc.ir.plan import SimPlan

ABI = 6  # HLC_RT_ABI the declarations below describe (tests check it against hlc_rt.h)

_CDEF = """
typedef double hlc_real;
typedef struct { const char *name; const char *description; const char *unit;
                 int32_t type; int32_t flags; } hlc_var_info;
typedef struct { hlc_var_info info; int32_t kind; int32_t index; int32_t negate; } hlc_alias;
typedef struct { hlc_real start_time, stop_time, interval, tolerance; } hlc_experiment;
typedef struct {
  int32_t abi; const char *name; const char *description; const char *generator;
  int32_t n_states, n_reals, n_params, n_discrete, n_zero_crossings, n_relations, n_reinits,
          n_assertions, n_aliases;
  const hlc_var_info *states, *derivatives, *reals, *params;
  const hlc_real *param_defaults;
  const hlc_var_info *discrete;
  const hlc_alias *aliases;
  const void *relations;
  const hlc_real *state_nominal;
  hlc_experiment experiment;
  int32_t linear_solver, jac_nnz;
  const int32_t *jac_colptr, *jac_rowind, *state_mirror;
  size_t work_bytes;
  void *initialize, *rhs, *jacobian, *outputs, *zero_crossings, *event_update,
       *next_time_event, *check;
} hlc_model;
typedef struct { const hlc_var_info *info; int32_t kind, index, negate, alias; } hlc_output_ref;
typedef struct { void *ctx; void *begin; void *row; void *end; } hlc_result_sink;
typedef struct { hlc_experiment run; int32_t linear_solver; long max_steps;
                 int32_t max_event_iterations; } hlc_sim_options;
typedef struct { long steps, rhs_evals, jac_evals, events, error_test_fails, nonlin_conv_fails;
                 long lin_setups, newton_iters, root_evals;
                 long state_events, time_events, silent_events, event_passes;
                 int32_t terminated;
                 long output_rows; double wall_seconds; hlc_real t_end;
                 const char *linear_solver; char message[1400]; } hlc_sim_stats;
const hlc_model *hlc_model_entry(void);
int hlc_model_validate(const hlc_model *m, char *err, size_t errlen);
void *hlc_data_new(const hlc_model *m);
void hlc_data_free(void *d);
int hlc_set_param(void *d, const char *name, double value, char *err, size_t errlen);
int hlc_output_refs(const hlc_model *m, hlc_output_ref *out);
void hlc_sim_options_default(const hlc_model *m, hlc_sim_options *opt);
int hlc_simulate(void *d, const hlc_sim_options *opt, hlc_result_sink *sink, hlc_sim_stats *st);
int hlc_memory_sink_open(hlc_result_sink *sink, const hlc_model *m, const int32_t *select,
                         int32_t n_select, char *err, size_t errlen);
long hlc_memory_sink_rows(const hlc_result_sink *sink);
int32_t hlc_memory_sink_width(const hlc_result_sink *sink);
const hlc_real *hlc_memory_sink_data(const hlc_result_sink *sink);
void hlc_memory_sink_free(hlc_result_sink *sink);
const char *hlc_sundials_version(void);
"""
_PARAM_DEPENDENT = 1 << 1
_ERRLEN = 2048

_ffi = cffi.FFI()
_ffi.cdef(_CDEF)
_load_lock = threading.Lock()


# hlc_sim_options.linear_solver (HLC_LINSOL_* in runtime/include/hlc_rt.h)
_LINEAR_SOLVERS = {"auto": 0, "dense": 1, "klu": 2, "band": 3}


class SimulationError(RuntimeError):
    """The simulation failed; `result` holds the rows computed before the failure."""

    def __init__(self, message: str, result: "SimResult"):
        super().__init__(message)
        self.result = result


class SimResult(Mapping[str, np.ndarray]):
    """Trajectories by name (``"time"`` first), plus the solver statistics in `stats`."""

    def __init__(self, names: list[str], columns: np.ndarray, stats: dict[str, Any]):
        self._names = names
        self._index = {n: k for k, n in enumerate(names)}
        self._columns = columns  # shape (len(names), rows), rows contiguous
        self.stats = stats

    def __getitem__(self, name: str) -> np.ndarray:
        k = self._index.get(name)
        if k is None:
            raise KeyError(_unknown(name, self._names, "result signal"))
        return self._columns[k]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return (f"<SimResult {len(self._names)} signals x {self._columns.shape[1]} rows, "
                f"t_end={self.stats.get('t_end')}>")


def _unknown(name: str, known: list[str], what: str) -> str:
    close = difflib.get_close_matches(name, known, n=1)
    return f"no {what} {name!r}" + (f" (did you mean {close[0]!r}?)" if close else "")


def _text(ptr) -> str:
    return _ffi.string(ptr).decode("utf-8", "replace") if ptr != _ffi.NULL else ""


class CompiledModel:
    """A built model loaded in this process (see module docstring)."""

    def __init__(self, build: BuildResult):
        self.build = build
        with _load_lock:
            self._lib = _ffi.dlopen(str(build.shared))
        m = self._lib.hlc_model_entry()
        if m.abi != ABI:
            raise RuntimeError(f"{build.shared}: runtime ABI {m.abi}, hlc.api expects {ABI}")
        err = _ffi.new("char[]", _ERRLEN)
        if self._lib.hlc_model_validate(m, err, _ERRLEN) != 0:
            raise RuntimeError(f"invalid model descriptor: {_text(err)}")
        self._model = m
        self.name = _text(m.name)
        self.parameters: dict[str, float] = {}
        self.dependent_parameters: dict[str, float] = {}
        for i in range(m.n_params):
            info = m.params[i]
            target = (self.dependent_parameters if info.flags & _PARAM_DEPENDENT
                      else self.parameters)
            target[_text(info.name)] = float(m.param_defaults[i])
        n = self._lib.hlc_output_refs(m, _ffi.NULL)
        refs = _ffi.new("hlc_output_ref[]", max(n, 1))
        self._lib.hlc_output_refs(m, refs)
        self.variables: list[str] = [_text(refs[k].info.name) for k in range(n)]
        self._output_index = {name: k for k, name in enumerate(self.variables)}
        e = m.experiment
        self.experiment = {"start_time": e.start_time, "stop_time": e.stop_time,
                           "interval": e.interval, "tolerance": e.tolerance}

    @property
    def executable(self) -> Path:
        """The standalone executable of the same build."""
        return self.build.exe

    def __repr__(self) -> str:
        return (f"<CompiledModel {self.name}: {len(self.parameters)} parameters, "
                f"{len(self.variables)} variables>")

    def simulate(self, stop_time: float | None = None, interval: float | None = None,
                 tolerance: float | None = None, params: Mapping[str, float] | None = None,
                 outputs: list[str] | None = None, start_time: float | None = None,
                 linear_solver: str = "auto") -> SimResult:
        """Simulate with the model's default experiment, overridden by the arguments.

        `linear_solver` is the executable's --linear-solver: "auto", "dense", "klu" or "band".

        Raises ValueError for unknown/invalid parameters or options, SimulationError when the
        solver or the model fails (with the partial result attached).
        """
        lib, m = self._lib, self._model
        select = None
        names = self.variables
        if outputs is not None:
            missing = [o for o in outputs if o not in self._output_index and o != "time"]
            if missing:
                raise KeyError(_unknown(missing[0], self.variables, "output variable"))
            names = [o for o in outputs if o != "time"]
            select = _ffi.new("int32_t[]", [self._output_index[o] for o in names] or [0])
        err = _ffi.new("char[]", _ERRLEN)
        d = lib.hlc_data_new(m)
        if d == _ffi.NULL:
            raise MemoryError("hlc_data_new failed")
        sink = _ffi.new("hlc_result_sink *")
        try:
            for pname, value in (params or {}).items():
                if lib.hlc_set_param(d, str(pname).encode(), float(value), err, _ERRLEN) != 0:
                    raise ValueError(_text(err))
            if linear_solver not in _LINEAR_SOLVERS:
                raise ValueError(f"linear_solver must be one of {', '.join(_LINEAR_SOLVERS)}, "
                                 f"not {linear_solver!r}")
            opt = _ffi.new("hlc_sim_options *")
            lib.hlc_sim_options_default(m, opt)
            opt.linear_solver = _LINEAR_SOLVERS[linear_solver]
            for field_name, value in (("start_time", start_time), ("stop_time", stop_time),
                                      ("interval", interval), ("tolerance", tolerance)):
                if value is not None:
                    setattr(opt.run, field_name, float(value))
            rc = lib.hlc_memory_sink_open(sink, m, select if select is not None else _ffi.NULL,
                                          len(names) if select is not None else 0, err, _ERRLEN)
            if rc != 0:
                raise ValueError(_text(err))
            st = _ffi.new("hlc_sim_stats *")
            rc = lib.hlc_simulate(d, opt, sink, st)
            rows, width = lib.hlc_memory_sink_rows(sink), lib.hlc_memory_sink_width(sink)
            ptr = lib.hlc_memory_sink_data(sink)
            if rows > 0 and ptr != _ffi.NULL:
                data = np.frombuffer(_ffi.buffer(ptr, rows * width * 8), dtype=np.float64)
                columns = np.ascontiguousarray(data.reshape(rows, width).T)
            else:
                columns = np.zeros((width, 0))
            stats = {"steps": st.steps, "rhs_evals": st.rhs_evals, "jac_evals": st.jac_evals,
                     "events": st.events, "state_events": st.state_events,
                     "time_events": st.time_events, "silent_events": st.silent_events,
                     "event_passes": st.event_passes,
                     "terminated": bool(st.terminated),
                     "error_test_fails": st.error_test_fails,
                     "nonlin_conv_fails": st.nonlin_conv_fails,
                     "lin_setups": st.lin_setups, "newton_iters": st.newton_iters,
                     "root_evals": st.root_evals,
                     "rows": st.output_rows,
                     "wall_seconds": st.wall_seconds, "t_end": st.t_end,
                     "linear_solver": _text(st.linear_solver), "status": rc,
                     "message": _text(st.message)}
            result = SimResult(["time", *names], columns, stats)
        finally:
            lib.hlc_memory_sink_free(sink)
            lib.hlc_data_free(d)
        if rc == 2:  # HLC_ERR_USAGE: bad experiment
            raise ValueError(stats["message"])
        if rc != 0:
            raise SimulationError(stats["message"] or f"simulation failed (status {rc})", result)
        return result


def compile_plan(plan: SimPlan, *, options: CodegenOptions | None = None,
                 keep_c: str | Path | None = None, extra_cflags: tuple[str, ...] = (),
                 cache_root: str | Path | None = None) -> CompiledModel:
    """Generate, build (cached) and load a plan."""
    return CompiledModel(build_plan(plan, options=options,
                                    keep_c=Path(keep_c) if keep_c is not None else None,
                                    extra_cflags=extra_cflags,
                                    cache_root=Path(cache_root) if cache_root is not None
                                    else None))


def plan_of(path: str | Path, model: str | None = None,
            lib_dirs: list[Path] | None = None) -> SimPlan:
    """The SimPlan of a model file, through the pipeline's `hlc.driver.plan_model`."""
    from hlc import driver  # lazily: the pipeline may not provide plan_model yet
    plan_model = getattr(driver, "plan_model", None)
    if plan_model is None:
        raise NotImplementedError("hlc.driver.plan_model is not available in this version of "
                                  "hlc: the pipeline from flat model to SimPlan is missing")
    if lib_dirs and "lib_dirs" in inspect.signature(plan_model).parameters:
        return plan_model(path, model, lib_dirs=lib_dirs).plan
    return plan_model(path, model).plan


def compile(path: str | Path, model: str | None = None, *,
            lib_dirs: list[Path] | None = None, options: CodegenOptions | None = None,
            keep_c: str | Path | None = None, extra_cflags: tuple[str, ...] = (),
            cache_root: str | Path | None = None) -> CompiledModel:
    """Compile a model file (``-m`` style `model` name optional) and load it.

    Through `hlc.driver.build_model`: an unchanged model (same .hlm files, options and hlc)
    is served by the source-level cache without running the pipeline.
    """
    from hlc import driver
    built = driver.build_model(path, model, lib_dirs, options=options,
                               keep_c=Path(keep_c) if keep_c is not None else None,
                               extra_cflags=extra_cflags,
                               cache_root=Path(cache_root) if cache_root is not None else None)
    return CompiledModel(built.build)
