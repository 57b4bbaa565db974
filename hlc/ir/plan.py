"""The simulation plan (stage 4 output: DAE + structural decisions -> `SimPlan`).

A `SimPlan` is everything a backend needs and nothing more: the storage layout of every
quantity (which vector and index of the runtime's `hlc_data` it lives in, see
`runtime/include/hlc_rt.h`), and ordered blocks of assignments and equation systems that compute
the unknowns -- once for initialization, and at every right-hand-side evaluation.  Expressions
are symengine expressions whose free symbols are the names in `layout` (plus the symbol `time`).
Deliberately not here: source-level structure, matching, BLT internals; the C text.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hlc.ir.dae import Assertion, Reinit, Relation

# Storage kinds, matching the vectors of hlc_data (and HLC_KIND_* of hlc_rt.h).
STATE, DERIVATIVE, REAL, PARAM, DISCRETE = "state", "der", "real", "param", "discrete"
TIME = "time"  # the name of the independent variable's symbol

Expr = Any  # a symengine expression


@dataclass(frozen=True, slots=True)
class Slot:
    """Where one named quantity lives: `kind` vector, `index` in it."""

    name: str  # hierarchical name, e.g. "seg[1].inertia.phi"; for derivatives "der(x)"
    kind: str  # STATE | DERIVATIVE | REAL | PARAM | DISCRETE
    index: int
    type: str = "Real"  # Real | Integer | Boolean (declared type)
    unit: str = ""
    description: str = ""
    output: bool = True  # written to result files


@dataclass(frozen=True, slots=True)
class Parameter:
    """A parameter: settable at run time unless `dependent` (then computed from others)."""

    slot: Slot
    default: float  # the value used when nobody sets it (dependent: a placeholder)
    dependent: Expr | None  # expression in other parameters, evaluated in initialize()


@dataclass(frozen=True, slots=True)
class Alias:
    """A variable eliminated as ``name = sign * target`` (for result files only)."""

    name: str
    target: str  # a name in the layout, or TIME
    negate: bool
    unit: str = ""
    description: str = ""


@dataclass(frozen=True, slots=True)
class Assign:
    """``target := expr``."""

    target: str
    expr: Expr


@dataclass(frozen=True, slots=True)
class LinearSystem:
    """Solve ``A * targets = b`` (dense, small): `matrix` is row-major, len(targets)^2."""

    targets: tuple[str, ...]
    matrix: tuple[Expr, ...]
    rhs: tuple[Expr, ...]
    mixed: bool = False  # the matrix depends on discrete values (a singular mode is solvable)
    # A torn mixed loop (its other unknowns are assigned after it): the whole loop's system, in
    # every unknown, solved instead whenever this matrix is not regular -- the minimum-norm split
    # of a singular mode is over all the loop's unknowns, not the tears alone.
    fallback: LinearSystem | None = None

    def exprs(self) -> tuple[Expr, ...]:
        """Every expression the block may evaluate (the fallback's included)."""
        more = self.fallback.exprs() if self.fallback is not None else ()
        return (*self.matrix, *self.rhs, *more)


@dataclass(frozen=True, slots=True)
class NonlinearSystem:
    """Solve ``residuals(tears) = 0`` by damped Newton over the tear variables.

    For given tear values, `inner` assignments compute the other unknowns of the block, then the
    residuals are evaluated.  `jacobian` (row-major d residual / d tear, total derivatives
    through `inner`) may be None: then the generated code uses finite differences.  The current
    values of the tears (from the previous step, or their start values) are the initial guess.
    """

    tears: tuple[str, ...]
    inner: tuple[Assign, ...]
    residuals: tuple[Expr, ...]
    jacobian: tuple[Expr, ...] | None
    label: str  # for error messages: the equations of the block


Block = Assign | LinearSystem | NonlinearSystem


def block_targets(b: Block) -> tuple[str, ...]:
    """The names a block computes."""
    if isinstance(b, Assign):
        return (b.target,)
    if isinstance(b, LinearSystem):
        return b.targets
    return (*b.tears, *(a.target for a in b.inner))


def block_exprs(b: Block) -> tuple[Expr, ...]:
    """Every expression a block may evaluate."""
    if isinstance(b, Assign):
        return (b.expr,)
    if isinstance(b, LinearSystem):
        return b.exprs()
    return (*(a.expr for a in b.inner), *b.residuals, *(b.jacobian or ()))


def live_blocks(blocks: list[Block], wanted: set[str]) -> list[Block]:
    """The blocks (in their order) that compute `wanted` names or what those depend on, found
    walking backwards."""
    live = set(wanted)
    kept: list[Block] = []
    for b in reversed(blocks):
        if live.isdisjoint(block_targets(b)):
            continue
        for e in block_exprs(b):
            live.update(s.name for s in e.free_symbols)
        kept.append(b)
    kept.reverse()
    return kept


@dataclass(frozen=True, slots=True)
class SparsityPattern:
    """CSC pattern of d xdot / d x (n_states columns), every diagonal entry present."""

    colptr: tuple[int, ...]
    rowind: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class SimPlan:
    name: str
    description: str
    states: tuple[Slot, ...]  # x[i]
    derivatives: tuple[Slot, ...]  # xdot[i], names "der(<state>)"
    reals: tuple[Slot, ...]  # v[i]: every other real unknown
    parameters: tuple[Parameter, ...]  # p[i]
    discrete: tuple[Slot, ...]  # d[i] (hybrid; empty for continuous models)
    aliases: tuple[Alias, ...]
    # Initialization: dependent parameters in order, then the initial system (states unknown).
    init_blocks: tuple[Block, ...]
    # Every right-hand-side evaluation: from t, x and p compute every real and xdot.
    ode_blocks: tuple[Block, ...]
    state_nominal: tuple[float, ...]
    experiment: tuple[tuple[str, float], ...]  # StartTime, StopTime, Interval, Tolerance
    jacobian_pattern: SparsityPattern
    generator: str  # "hlc <version>"
    # Hybrid part (empty for continuous models), see DESIGN.md §4 and hlc_rt.h:
    discrete_start: tuple[Assign, ...] = ()  # d (and pre(d)) before the initial event iteration
    discrete_blocks: tuple[Assign, ...] = ()  # every event-iteration pass, after the reals
    relations: tuple[Relation, ...] = ()  # state events first (zero-crossing k = relation k)
    reinits: tuple[Reinit, ...] = ()  # targets are state names
    assertions: tuple[Assertion, ...] = ()  # conditions that are true when the check fails

    def slot(self, name: str) -> Slot:
        """Look a quantity up by name (linear; for tests and tools, not hot paths)."""
        for group in (self.states, self.derivatives, self.reals, self.discrete):
            for s in group:
                if s.name == name:
                    return s
        for p in self.parameters:
            if p.slot.name == name:
                return p.slot
        raise KeyError(name)
