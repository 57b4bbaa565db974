"""Matrix concatenation `[a, b; c, d]` by Modelica's rules (scalars 1 x 1, vectors columns),
both when evaluated at compile time and when flattened: `[v1, v2]` of two n-vectors is n x 2.
(It once gave a 1 x 2 x n array that crashed the evaluator and was bound to the wrong elements.)"""

from __future__ import annotations

from pathlib import Path

import pytest

from hlc.diagnostics import HlcError
from hlc.driver import front_end
from hlc.ir import pretty

MODEL = """model Cat
  parameter Real a[3, 2] = [1, 2; 3, 4; 5, 6];
  parameter Real b[3, 2] = [a[:, 1], 2*a[:, 2]];
  parameter Real c[4, 2] = [b; 7, 8];
  parameter Integer n = size(c, 1);
  parameter Real d = c[3, 2] + n;
  Real x(start=0, fixed=true);
equation
  der(x) = d;
end Cat;
"""


def test_vector_columns_and_stacking(tmp_path: Path):
    f = tmp_path / "Cat.hlm"
    f.write_text(MODEL)
    text = pretty.flat_model(front_end(f).flat)
    for line in ("b[3,1] = a[3,1]", "b[3,2] = 2 * a[3,2]", "c[3,2] = b[3,2]", "c[4,1] = 7",
                 "n = 4"):
        assert line in text, line


def test_block_heights_must_agree(tmp_path: Path):
    f = tmp_path / "Bad.hlm"
    f.write_text(MODEL.replace("[b; 7, 8]", "[a[:, 1], {1, 2}]"))
    with pytest.raises(HlcError) as e:
        front_end(f)
    d = e.value.diagnostics[0]
    assert d.code == "E306" and "blocks have different numbers of rows (3, 2)" in d.message
    assert (d.span.line, d.span.col) == (4, 28)
