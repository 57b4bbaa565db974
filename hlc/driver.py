"""The pipeline, spelled out: one line per stage, every intermediate IR returned.

    .hlm --parse--> AST --resolve/instantiate/flatten--> FlatModel --balance--> checked model
         --aliases/symbolic--> Dae --structural analysis/reassembly--> SimPlan --codegen--> C
"""

from __future__ import annotations

import gc
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from hlc.diagnostics import Diagnostic, Span, error
from hlc.grammar.parser import parse_file
from hlc.ir import ast
from hlc.ir.flat import FlatModel
from hlc.passes.frontend.balance import Balance, check_balance
from hlc.passes.frontend.classes import ClassNode
from hlc.passes.frontend.loader import LIBRARY_DIR, Library
from hlc.passes.frontend.model import flatten_class
from hlc.ir.dae import Dae
from hlc.ir.plan import SimPlan
from hlc.ir.structure import StructuralResult


@dataclass
class Artifacts:
    """Everything the pipeline produced for one model."""

    model: ClassNode
    flat: FlatModel
    balance: Balance
    warnings: list[Diagnostic] = field(default_factory=list)
    dae: Dae | None = None
    structure: StructuralResult | None = None
    plan: SimPlan | None = None
    library: Library | None = field(default=None, repr=False)  # what resolution loaded


def parse(path: str | Path) -> ast.Module:
    """Stage 1 alone (for `hlc emit ast`)."""
    return parse_file(path)


def front_end(path: str | Path, model: str | None = None,
              lib_dirs: list[Path] | None = None) -> Artifacts:
    """Parse, resolve, instantiate, flatten and balance-check one model."""
    with gc_paused():  # millions of small acyclic records: gen-2 passes cost a third
        library = Library(lib_dirs)                  # library/ and --lib folders, loaded lazily
        classes = library.load_user_file(Path(path))  # parse: text -> AST -> class tree
        cls = select_model(library, classes, model)  # the model to build (-m, or the only one)
        flat, warnings = flatten_class(cls)          # resolve, instantiate, connect, flatten
        balance = check_balance(flat, _declarations(cls))  # equations == unknowns, or culprits
    return Artifacts(cls, flat, balance, warnings, library=library)


@contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector (the front end makes no reference cycles worth
    collecting mid-run; measured: 9.0 s -> 6.0 s for 10,000 components; the passes: 7.9 ->
    5.4 s for the 1,000-segment chain)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


_gc_paused = gc_paused


def plan_model(path: str | Path, model: str | None = None,
               lib_dirs: list[Path] | None = None) -> Artifacts:
    """Everything up to the simulation plan (what code generation consumes)."""
    from hlc.passes.reassemble import reassemble
    from hlc.passes.symbolic.to_dae import to_dae
    art = front_end(path, model, lib_dirs)           # parse ... balance
    with gc_paused():  # as in the front end: 30-40 % of the passes' time at N = 1,000
        art.dae = to_dae(art.flat)                   # aliases eliminated, symengine residuals
        art.plan, art.structure, warnings = reassemble(art.dae)  # index reduction, BLT, blocks
        art.plan = inputs_as_parameters(art.plan, art.flat, art.dae.inputs)  # storage of inputs
    art.warnings += warnings
    return art


def inputs_as_parameters(plan: SimPlan, flat: FlatModel, inputs: tuple[str, ...]) -> SimPlan:
    """Top-level inputs get storage: one run-time settable parameter slot each (after the
    parameters), with the input's literal start value (else 0) as default.

    The structural passes treat a top-level input as known (like a parameter), so generated
    code reads it from `p[]`: the executable sets it like a parameter (`-p u=1`, constant over
    the run) and an FMU sets it between communication steps (hlc/fmu)."""
    if not inputs:
        return plan
    import dataclasses
    from hlc.ir.expr import Bool, Num, Unary
    from hlc.ir.plan import PARAM, Parameter, Slot
    by_name = {v.name: v for v in flat.variables}
    extra = []
    for k, name in enumerate(inputs):
        v = by_name[name]
        start, default = v.start, 0.0
        negate = isinstance(start, Unary) and start.op == "-"
        if negate:
            start = start.operand  # type: ignore[union-attr]
        if isinstance(start, (Num, Bool)):
            default = float(start.value) * (-1.0 if negate else 1.0)
        unit = v.attribute("unit", "")
        slot = Slot(name, PARAM, len(plan.parameters) + k, v.type,
                    unit if isinstance(unit, str) else "", v.comment)
        extra.append(Parameter(slot, default, None))
    return dataclasses.replace(plan, parameters=plan.parameters + tuple(extra))


def _declarations(cls: ClassNode) -> dict[str, Span]:
    """The model's own components (inherited ones too) and where they are declared."""
    return {name: e.element.span for name, e in cls.table().items()
            if isinstance(e.element, ast.Component)}


def select_model(library: Library, classes: list[ClassNode], name: str | None) -> ClassNode:
    """`-m Pkg.Model`, or the file's only top-level model (E208 otherwise)."""
    if name:
        parts = tuple(name.split("."))
        if not all(p.isidentifier() for p in parts):
            raise error("E208", f"`{name}` is not a class name", None)
        return library.resolve_absolute(ast.Name(parts, classes[0].span)) \
            if parts[0] in library.roots or library.top_level(parts[0]) else _missing(name, classes)
    models = [c for c in classes if c.kind in ("model", "block")]
    if len(models) == 1:
        return models[0]
    if not models:
        raise error("E208", "the file has no top-level model", classes[0].span,
                    help="name one with -m, e.g. -m " + _example(classes))
    raise error("E208", "the file has several models: " + ", ".join(m.name for m in models),
                models[1].span, help=f"choose one with -m {models[0].name}")


def _missing(name: str, classes: list[ClassNode]) -> ClassNode:
    raise error("E208", f"model `{name}` not found", None,
                help=f"top-level classes here: {', '.join(c.name for c in classes)}")


def _example(classes: list[ClassNode]) -> str:
    for c in classes:
        for child in c.children.values():
            if child.kind in ("model", "block"):
                return child.qualname
    return classes[0].qualname


# ------------------------------------------------------------------------------------------
# build with the source-level cache
# ------------------------------------------------------------------------------------------

@dataclass
class Built:
    """`build_model`'s answer: the artifacts and what the pipeline reported."""

    name: str                     # the model's qualified name (SimPlan.name)
    build: "BuildResult"          # the executable and shared library (hlc.codegen.build)
    warnings: list[Diagnostic]
    source_hit: bool              # served by the source cache: no front end, passes, codegen
    artifacts: Artifacts | None   # the pipeline's IRs (None on a source-cache hit)


def build_model(path: str | Path, model: str | None = None,
                lib_dirs: list[Path] | None = None, *, options=None,
                keep_c: Path | None = None, extra_cflags: tuple[str, ...] = (),
                toolchain=None, cache_root: Path | None = None) -> Built:
    """`hlc build`: the whole pipeline and the C build, both cached.

    First the source cache (hlc/codegen/source_cache.py) is asked: if the hlc sources, the
    options, the toolchain and every .hlm file the previous build of this model read (and
    the folders it searched) are unchanged, its executable is served without running the
    front end, the passes or the code generator.  Otherwise `plan_model` + `build_plan` run
    as usual (the C build is still skipped when the generated C is unchanged) and the record
    is rewritten.  `keep_c` always runs the pipeline (the C sources are not kept in the
    cache).
    """
    from hlc.codegen import CodegenOptions, build_plan, find_toolchain
    from hlc.codegen import source_cache as sc
    from hlc.codegen.build import EXE_NAME, SHARED_NAME, BuildResult
    from hlc.codegen.cache import cache_root as default_root
    import time
    t0 = time.monotonic()
    tc = toolchain or find_toolchain()
    root = Path(cache_root) if cache_root is not None else default_root()
    opts = options or CodegenOptions()
    dirs = [Path(d) for d in (lib_dirs or [])] + [_library_dir()]
    key = sc.source_key(Path(path), model, dirs, target="exe", options=opts,
                        extra_cflags=tuple(extra_cflags), toolchain=tc)
    if keep_c is None:
        hit = sc.lookup(key, root, (EXE_NAME, SHARED_NAME))
        if hit is not None:
            ready = (hit.dir / ".ready").read_text()
            result = BuildResult(hit.build_key, hit.dir, hit.dir / EXE_NAME,
                                 hit.dir / SHARED_NAME, True, time.monotonic() - t0, ready)
            return Built(hit.name, result, [sc.load_diagnostic(w) for w in hit.warnings],
                         True, None)
    before = sc.listings_of(dirs)
    # The runtime library does not depend on the model: on a cold cache, gcc compiles it on
    # another core while the front end and the passes run here (build_files then finds it
    # ready, or waits for its lock).
    runtime = threading.Thread(target=_prebuild_runtime, args=(tc, tuple(extra_cflags),
                                                               cache_root), daemon=True)
    runtime.start()
    try:
        art = plan_model(path, model, lib_dirs)
        result = build_plan(art.plan, options=options, keep_c=keep_c,
                            extra_cflags=extra_cflags, toolchain=tc, cache_root=cache_root)
    finally:
        runtime.join()
    lib = getattr(art, "library", None)  # (absent when a test stubs plan_model)
    user = {id(c) for c in lib.user_classes} if lib is not None else set()
    record = None if lib is None else sc.SourceRecord.of_library(
        Path(path), lib.lib_dirs, [i for i, c in lib.roots.items() if id(c) not in user], before)
    if record is not None:  # None: the sources changed while the pipeline ran
        sc.store(key, root, record, build_key=result.key, name=art.plan.name,
                 warnings=[sc.dump_diagnostic(w) for w in art.warnings])
    return Built(art.plan.name, result, list(art.warnings), False, art)


def _prebuild_runtime(tc, extra_cflags: tuple[str, ...], cache_root: Path | None) -> None:
    from hlc.codegen.build import runtime_library
    try:
        runtime_library(tc, extra_cflags=extra_cflags, cache_root=cache_root, background=True)
    except Exception:  # noqa: BLE001 -- build_files builds it again and reports the error
        pass


def _library_dir() -> Path:
    return LIBRARY_DIR
