"""Compile generated C against the runtime: cached static runtime library, parallel compiles.

Recipe (runtime/README.md):

1. The runtime (``runtime/src``) is compiled once per (runtime sources, compiler, flags,
   SUNDIALS) into a cached ``libhlcrt.a`` (PIC, without ``main``) plus ``main_exe.o``.
2. The generated files are compiled in parallel (``os.cpu_count()`` jobs) with ``-O1``
   (toolchain.md §3: about 2x faster to compile than -O2 at the same speed) plus
   ``-fstrict-aliasing``, and ``-fPIC``, so the same objects link into both artifacts.
3. Link the executable (objects + main_exe.o + runtime + SUNDIALS/KLU static libs) and the
   shared library for cffi (runtime whole-archived, SUNDIALS symbols hidden).

Both steps go through `cache.locked_entry`: an unchanged plan is a cache hit and compiles
nothing.  Toolchain problems become `HlcError`s: E601 no C compiler, E602 the C compiler
rejected generated code (an hlc bug; the log is kept), E603 no SUNDIALS (run `make bootstrap`).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import hlc
from hlc.codegen.cache import digest, locked_entry
from hlc.codegen.context import COLD_MARKER
from hlc.codegen.render import target_manifest
from hlc.diagnostics import error

REPO = Path(hlc.__file__).resolve().parents[1]
RUNTIME = REPO / "runtime"
RUNTIME_CFLAGS = ("-std=c11", "-O2", "-fPIC")
# -fstrict-aliasing (on from -O2, not at -O1): the generated code accesses its arrays only as
# what they are, and knowing that lets gcc keep values in registers across stores -- the
# aircraft's runs 3 % faster, the same results to the bit, no slower to compile
# (bench/README.md, session 9)
MODEL_CFLAGS = ("-std=c11", "-O1", "-fstrict-aliasing", "-fPIC")
COLD_CFLAGS = ("-O0",)  # files of run-once code (their first lines hold COLD_MARKER)
EXE_NAME, SHARED_NAME = "model", "libmodel.so"


@dataclass(frozen=True)
class Toolchain:
    """The C compiler and the SUNDIALS build that artifacts are made with."""

    cc: str                 # absolute path of the compiler
    identity: str           # `cc --version` first line + target triple (part of cache keys)
    sundials: dict          # the record written by scripts/sundials.sh
    runtime: Path = RUNTIME

    def runtime_flags(self, extra: tuple[str, ...] = ()) -> list[str]:
        flags = [*RUNTIME_CFLAGS, *extra, f"-I{self.runtime / 'include'}"]
        flags += [f"-I{d}" for d in self.sundials["include_dirs"]]
        return flags + [f"-D{d}" for d in self.sundials.get("defines", [])]

    def model_flags(self, extra: tuple[str, ...] = ()) -> list[str]:
        return [*MODEL_CFLAGS, *extra, f"-I{self.runtime / 'include'}"]

    def link_libs(self) -> list[str]:
        return list(self.sundials["static_libs"]) + list(self.sundials.get("system_libs", []))


@dataclass(frozen=True)
class BuildResult:
    key: str
    dir: Path
    exe: Path
    shared: Path
    cached: bool
    seconds: float
    log: str = field(repr=False, default="")


def _sundials_record() -> dict:
    candidates = []
    if os.environ.get("HLC_SUNDIALS_JSON"):
        candidates.append(Path(os.environ["HLC_SUNDIALS_JSON"]))
    candidates += [Path(sys.prefix) / "sundials.json", REPO / ".venv" / "sundials.json"]
    for path in candidates:
        if path.is_file():
            info = json.loads(path.read_text())
            missing = [p for p in info.get("include_dirs", []) + info.get("static_libs", [])
                       if not Path(p).exists()]
            if missing:
                raise error("E603", f"the SUNDIALS build recorded in {path} is incomplete "
                            f"({missing[0]} is missing)", None,
                            help="run `make bootstrap` (or `make sundials`) to rebuild it")
            return info
    raise error("E603", "SUNDIALS was not found (no sundials.json in "
                + ", ".join(str(c.parent) for c in candidates) + ")", None,
                help="run `make bootstrap` in the hlc checkout")


_TOOLCHAINS: dict[str, Toolchain] = {}


def find_toolchain(cc: str | None = None) -> Toolchain:
    """The compiler (`cc`, else $CC, else gcc/cc on PATH) and SUNDIALS; memoized."""
    name = cc or os.environ.get("CC") or "gcc"
    if name in _TOOLCHAINS:
        return _TOOLCHAINS[name]
    path = shutil.which(name) or (shutil.which("cc") if cc is None and name == "gcc" else None)
    if path is None:
        raise error("E601", f"the C compiler `{name}` was not found", None,
                    help="install gcc (Debian: apt-get install gcc) or set CC")
    try:
        version = subprocess.run([path, "--version"], capture_output=True, text=True,
                                 timeout=60).stdout.splitlines()[:1]
        machine = subprocess.run([path, "-dumpmachine"], capture_output=True, text=True,
                                 timeout=60).stdout.strip()
    except (OSError, subprocess.SubprocessError) as exc:
        raise error("E601", f"the C compiler `{path}` does not run: {exc}", None) from None
    tc = Toolchain(path, f"{path} {version[0] if version else '?'} {machine}",
                   _sundials_record())
    _TOOLCHAINS[name] = tc
    return tc


# ------------------------------------------------------------------------------------------
# running the compiler
# ------------------------------------------------------------------------------------------

class _Failure(Exception):
    def __init__(self, cmd: list[str], output: str):
        super().__init__(output)
        self.cmd, self.output = cmd, output


def _run(cmd: list[str], cwd: Path, log: list[str]) -> None:
    log.append("$ " + " ".join(cmd))
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    out = (proc.stdout + proc.stderr).strip()
    if out:
        log.append(out)
    if proc.returncode != 0:
        raise _Failure(cmd, out)


def _parallel(jobs: list[list[str]], cwd: Path, log: list[str]) -> None:
    """Run compiler commands with os.cpu_count() workers; the first failure wins."""
    logs: list[list[str]] = [[] for _ in jobs]
    workers = max(1, min(len(jobs), os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_run, cmd, cwd, logs[i]) for i, cmd in enumerate(jobs)]
        failure = None
        for f in futures:
            try:
                f.result()
            except _Failure as exc:
                failure = failure or exc
    for entry in logs:
        log.extend(entry)
    if failure:
        raise failure


def _compile_error(what: str, exc: _Failure, log_path: Path) -> Exception:
    lines = exc.output.splitlines()
    shown = "\n".join(lines[:20]) + (f"\n... ({len(lines) - 20} more lines)" if len(lines) > 20
                                     else "")
    return error("E602", f"the C compiler failed on {what}", None,
                 notes=[shown or "(no compiler output)", f"full log: {log_path}"],
                 help="this is a bug in hlc; please report it with the log")


# ------------------------------------------------------------------------------------------
# runtime library
# ------------------------------------------------------------------------------------------

def _runtime_sources(tc: Toolchain, target: str) -> tuple[list[Path], list[Path]]:
    manifest = target_manifest(target)
    src = tc.runtime / "src"
    return ([src / n for n in manifest["runtime"]], [src / n for n in manifest["exe_only"]])


def _runtime_signature(tc: Toolchain, target: str, extra: tuple[str, ...]) -> list[bytes | str]:
    lib_src, exe_src = _runtime_sources(tc, target)
    headers = sorted((tc.runtime / "include").glob("*.h"))
    parts: list[bytes | str] = ["runtime", tc.identity, json.dumps(tc.sundials, sort_keys=True),
                                " ".join(tc.runtime_flags(extra))]
    for path in [*lib_src, *exe_src, *headers]:
        parts += [path.name, path.read_bytes()]
    return parts


# Prefix of the compiler commands of a build that runs beside the front end (`background`):
# at a lower priority, gcc takes the core Python leaves free and no more (measured: with two
# gcc at the same priority the aircraft's front end and passes took 7.0-8.3 s instead of 5.9).
BACKGROUND = ("nice", "-n", "10")


def runtime_library(tc: Toolchain, *, target: str = "exe", extra_cflags: tuple[str, ...] = (),
                    cache_root: Path | None = None, background: bool = False
                    ) -> tuple[Path, Path]:
    """(libhlcrt.a, main_exe.o), compiled once per runtime/compiler/flags/SUNDIALS;
    `background`: at a lower CPU priority (see BACKGROUND)."""
    key = digest(_runtime_signature(tc, target, extra_cflags))
    with locked_entry(key, root=cache_root) as entry:
        lib, main_obj = entry.path / "libhlcrt.a", entry.path / "main_exe.o"
        if entry.hit:
            return lib, main_obj
        lib_src, exe_src = _runtime_sources(tc, target)
        log: list[str] = []
        flags = tc.runtime_flags(extra_cflags)
        try:
            objs = [entry.path / (s.stem + ".o") for s in lib_src]
            prefix = BACKGROUND if background and shutil.which(BACKGROUND[0]) else ()
            _parallel([[*prefix, tc.cc, *flags, "-c", str(s), "-o", str(o)]
                       for s, o in zip(lib_src + exe_src, objs + [main_obj])], entry.path, log)
            lib.unlink(missing_ok=True)
            _run(["ar", "rcs", str(lib), *map(str, objs)], entry.path, log)
        except _Failure as exc:
            entry.mark_failed("\n".join(log))
            raise _compile_error("the hlc runtime", exc, entry.failed) from None
        for o in objs:
            o.unlink(missing_ok=True)
        entry.mark_ready("\n".join(log))
        return lib, main_obj


# ------------------------------------------------------------------------------------------
# model artifacts
# ------------------------------------------------------------------------------------------

def file_cflags(text: str) -> tuple[str, ...]:
    """Flags for one generated file beyond the model flags: -O0 for run-once code."""
    return COLD_CFLAGS if COLD_MARKER in text[:4096] else ()


def build_files(files: dict[str, str], *, target: str = "exe", toolchain: Toolchain | None = None,
          extra_cflags: tuple[str, ...] = (), keep_c: Path | None = None,
          cache_root: Path | None = None) -> BuildResult:
    """Compile generated `files` ({name: C text}) into an executable and a shared library.

    `extra_cflags` (e.g. ``-Wall -Wextra -Werror`` in tests) apply to runtime and model code
    and are part of the cache keys.  `keep_c` also writes the C files into that folder.
    """
    t0 = time.monotonic()
    tc = toolchain or find_toolchain()
    if keep_c is not None:
        keep_c.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            (keep_c / name).write_text(text)
    lib, main_obj = runtime_library(tc, target=target, extra_cflags=extra_cflags,
                                    cache_root=cache_root)
    mflags = tc.model_flags(extra_cflags)
    link = tc.link_libs()
    shared_ld = list(tc.sundials.get("shared_ldflags", []))
    parts: list[bytes | str] = ["model", hlc.__version__, target, str(lib), " ".join(mflags),
                                " ".join(COLD_CFLAGS),
                                " ".join(link + shared_ld)]
    parts += _runtime_signature(tc, target, extra_cflags)
    for name in sorted(files):
        parts += [name, files[name]]
    key = digest(parts)
    with locked_entry(key, root=cache_root) as entry:
        exe, so = entry.path / EXE_NAME, entry.path / SHARED_NAME
        if entry.hit:
            return BuildResult(key, entry.path, exe, so, True, time.monotonic() - t0,
                               entry.ready.read_text())
        log: list[str] = []
        work = entry.path / "src"
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        try:
            srcs = sorted(files, key=lambda n: (-len(files[n]), n))  # big files first
            for name in srcs:
                (work / name).write_text(files[name])
            objs = [work / (Path(n).stem + ".o") for n in srcs]
            _parallel([[tc.cc, *mflags, *file_cflags(files[n]), "-c", n, "-o", o.name]
                       for n, o in zip(srcs, objs)], work, log)
            objs_s = [str(o) for o in objs]
            _parallel([
                [tc.cc, *objs_s, str(main_obj), str(lib), *link, "-o", str(exe)],
                [tc.cc, "-shared", *objs_s, "-Wl,--whole-archive", str(lib),
                 "-Wl,--no-whole-archive", *shared_ld, *link, "-Wl,--no-undefined",
                 "-o", str(so)],
            ], work, log)
        except _Failure as exc:
            entry.mark_failed("\n".join(log))
            what = "the generated model code" if "-c" in exc.cmd else "linking the model"
            raise _compile_error(what, exc, entry.failed) from None
        shutil.rmtree(work, ignore_errors=True)
        text = "\n".join(log)
        entry.mark_ready(text)
        return BuildResult(key, entry.path, exe, so, False, time.monotonic() - t0, text)


# ------------------------------------------------------------------------------------------
# FMU binary (hlc/fmu): the model, the runtime and the FMI wrapper in one shared object
# ------------------------------------------------------------------------------------------


def _fmi_sources(tc: Toolchain, fmi: int) -> list[Path]:
    return [tc.runtime / "fmi" / "fmu_core.c", tc.runtime / "fmi" / f"fmi{fmi}.c"]


def build_fmu_binary(files: dict[str, str], identifier: str, *, fmi: int, cs: bool, me: bool,
                     toolchain: Toolchain | None = None, extra_cflags: tuple[str, ...] = (),
                     cache_root: Path | None = None) -> Path:
    """Compile generated `files` (the model's C plus hlc/fmu's fmu_info.c) with the FMI `fmi`
    (2 or 3) wrapper into ``<identifier>.so`` (cached; returns its path in the cache).

    The runtime is whole-archived and SUNDIALS/KLU linked statically with their symbols hidden
    (`shared_ldflags`); a version script exports the fmi2*/fmi3* functions only, so two FMUs
    (or another SUNDIALS) in one process never bind to each other's symbols.
    """
    if not identifier.isidentifier() or not identifier.isascii():
        raise ValueError(f"bad model identifier {identifier!r}")
    tc = toolchain or find_toolchain()
    if cache_root is not None:  # the compiler runs in the entry's folder: absolute paths
        cache_root = Path(cache_root).resolve()
    lib, _ = runtime_library(tc, extra_cflags=extra_cflags, cache_root=cache_root)
    fmi_dir = tc.runtime / "fmi"
    mflags = tc.model_flags(extra_cflags) + [f"-I{fmi_dir}"]  # fmu_info.c: fmu_core.h
    wflags = tc.runtime_flags(extra_cflags) + [f"-I{fmi_dir}", f"-I{fmi_dir / 'include' / f'fmi{fmi}'}"]
    wflags += [f for f, on in (("-DHLC_FMU_CS=1", cs), ("-DHLC_FMU_ME=1", me)) if on]
    link = tc.link_libs()
    shared_ld = list(tc.sundials.get("shared_ldflags", []))
    wrapper = _fmi_sources(tc, fmi)
    parts: list[bytes | str] = ["fmu", hlc.__version__, identifier, str(fmi), str(lib),
                                " ".join(mflags), " ".join(wflags), " ".join(COLD_CFLAGS),
                                " ".join(link + shared_ld)]
    parts += _runtime_signature(tc, "exe", extra_cflags)
    for path in [*wrapper, fmi_dir / "fmu_core.h", *sorted((fmi_dir / "include").rglob("*.h"))]:
        parts += [path.name, path.read_bytes()]
    for name in sorted(files):
        parts += [name, files[name]]
    key = digest(parts)
    with locked_entry(key, root=cache_root) as entry:
        so = entry.path / f"{identifier}.so"
        if entry.hit:
            return so
        log: list[str] = []
        work = entry.path / "src"
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        try:
            srcs = sorted(files, key=lambda n: (-len(files[n]), n))
            for name in srcs:
                (work / name).write_text(files[name])
            objs = [work / (Path(n).stem + ".o") for n in srcs]
            wobjs = [work / ("hlcfmi_" + p.stem + ".o") for p in wrapper]
            jobs = [[tc.cc, *mflags, *file_cflags(files[n]), "-c", n, "-o", o.name]
                    for n, o in zip(srcs, objs)]
            jobs += [[tc.cc, *wflags, "-c", str(p), "-o", o.name] for p, o in zip(wrapper, wobjs)]
            _parallel(jobs, work, log)
            script = work / "exports.map"
            script.write_text(f"{{ global: fmi{fmi}*; local: *; }};\n")
            _run([tc.cc, "-shared", *map(str, objs + wobjs), "-Wl,--whole-archive", str(lib),
                  "-Wl,--no-whole-archive", *shared_ld, *link, "-Wl,--no-undefined",
                  f"-Wl,--version-script={script}", "-o", str(so)], work, log)
        except _Failure as exc:
            entry.mark_failed("\n".join(log))
            what = "the FMU's C code" if "-c" in exc.cmd else "linking the FMU"
            raise _compile_error(what, exc, entry.failed) from None
        shutil.rmtree(work, ignore_errors=True)
        entry.mark_ready("\n".join(log))
        return so
