"""The `hlc` command line: argument parsing, diagnostics rendering and exit codes.

Exit codes: 0 success, 1 a problem in the model (diagnostics printed), 2 bad usage,
3 an internal error (a bug in hlc: reported without a traceback unless HLC_DEBUG is set).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
from pathlib import Path
from typing import Callable

from hlc import __version__
from hlc.codes import CODES
from hlc.diagnostics import Diagnostic, HlcError, render_text, to_json

EXIT_OK, EXIT_MODEL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: error: {message}")


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--lib", action="append", type=Path, default=[], metavar="DIR",
                        help="add a library folder (library/ is always on the path)")
    common.add_argument("--diagnostics", choices=("text", "json"), default="text",
                        help="how to print errors and warnings (default: text)")
    p = _Parser(prog="hlc", description="hlc: a model compiler for high-lift actuation systems.")
    p.add_argument("--version", action="version", version=f"hlc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check", parents=[common], help="parse, flatten and count equations",
                           description="Check a model: print its balance summary; exit 0 if "
                           "balanced.")
    check.add_argument("file", type=Path)
    check.add_argument("-m", "--model", help="model to check (default: the file's only model)")

    emit = sub.add_parser("emit", parents=[common], help="print an intermediate representation",
                          description="Print a stable, readable dump of one pipeline stage: "
                          "ast (parsed file), flat (flattened model), dae (aliases eliminated), "
                          "structure (index reduction, states, blocks), plan (storage and "
                          "blocks), c (generated C).")
    emit.add_argument("stage", choices=("ast", "flat", "dae", "structure", "plan", "c"))
    emit.add_argument("file", type=Path)
    emit.add_argument("-m", "--model", help="model to flatten (default: the file's only model)")

    build = sub.add_parser("build", parents=[common], help="compile a model to an executable",
                           description="Generate C, compile it (cached) and copy the "
                           "simulation executable to -o.")
    build.add_argument("file", type=Path)
    build.add_argument("-m", "--model", help="model to build (default: the file's only model)")
    build.add_argument("-o", "--output", type=Path, metavar="EXE",
                       help="executable to write (default: ./<model name>)")
    build.add_argument("--keep-c", type=Path, metavar="DIR",
                       help="also write the generated C files into DIR")

    simulate = sub.add_parser("simulate", parents=[common], help="build and run a model",
                              description="Build the model (cached), run its executable and "
                              "write the result file.")
    simulate.add_argument("file", type=Path)
    simulate.add_argument("-m", "--model", help="model to simulate (default: the file's only "
                          "model)")
    simulate.add_argument("-o", "--output", type=Path, metavar="RESULT",
                          help="result file, .csv or .mat (default: ./<model name>_res.csv)")
    simulate.add_argument("--stop-time", type=float, metavar="T",
                          help="end of the simulation (default: the experiment annotation)")
    simulate.add_argument("--interval", type=float, metavar="DT",
                          help="output interval (default: the experiment annotation)")
    simulate.add_argument("--tolerance", type=float, metavar="TOL",
                          help="relative tolerance of CVODE (default: the annotation, or 1e-6)")
    simulate.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                          help="set a parameter (repeatable)")

    doc = sub.add_parser("doc", help="render the library reference (Markdown)",
                         description="Render a Markdown reference of every class (description, "
                         "parameters with units and defaults, connectors) from the .hlm sources "
                         "of library/ (or the given folders/files).")
    doc.add_argument("paths", type=Path, nargs="*", metavar="PATH",
                     help="library folders or .hlm files (default: library/)")
    doc.add_argument("-p", "--package", help="only this package (qualified name), e.g. HighLift")
    doc.add_argument("-o", "--output", type=Path, metavar="FILE",
                     help="write to FILE instead of standard output")

    explain = sub.add_parser("explain", help="describe a diagnostic code")
    explain.add_argument("code", help="e.g. E101")

    from hlc.campaign import cli as campaign_cli
    from hlc.fmu import cli as fmu_cli
    from hlc.kpd import cli as kpd_cli
    kpd_cli.register(sub, common)
    campaign_cli.register(sub, common)
    fmu_cli.register(sub, common)
    return p


def _check(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc.driver import front_end
    art = front_end(args.file, args.model, args.lib)
    print(art.balance.summary(art.flat.name))
    return EXIT_OK, art.warnings


def _emit(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc import driver
    from hlc.ir import pretty
    if args.stage == "ast":
        sys.stdout.write(pretty.module(driver.parse(args.file)))
        return EXIT_OK, []
    if args.stage == "flat":
        art = driver.front_end(args.file, args.model, args.lib)
        sys.stdout.write(pretty.flat_model(art.flat))
        return EXIT_OK, art.warnings
    art = driver.plan_model(args.file, args.model, args.lib)
    if args.stage == "dae":
        sys.stdout.write(pretty.dae(art.dae))
    elif args.stage == "structure":
        from hlc.ir.structure_pretty import structure
        sys.stdout.write(structure(art.structure))
    elif args.stage == "plan":
        sys.stdout.write(pretty.plan(art.plan))
    else:
        from hlc.codegen import generate
        for path, text in generate(art.plan).items():
            sys.stdout.write(f"/* ==== {path} ==== */\n{text}")
    return EXIT_OK, art.warnings


def _plan(args: argparse.Namespace):
    """The pipeline up to the SimPlan (hlc.driver.plan_model) for build/simulate."""
    from hlc import driver
    return driver.plan_model(args.file, args.model, args.lib)


def _file_stem(model_name: str) -> str:
    """A file-name-safe short model name: the last dotted part, odd characters replaced."""
    import re
    short = model_name.rsplit(".", 1)[-1] or "model"
    return re.sub(r"[^A-Za-z0-9_+-]", "_", short)


def _build_exe(args: argparse.Namespace):
    """The model's build (driver.build_model: served by the source cache when nothing it read
    changed); returns the driver's Built record."""
    from hlc import driver
    return driver.build_model(args.file, args.model, args.lib,
                              keep_c=getattr(args, "keep_c", None))


def _check_output(out: Path) -> None:
    """The executable's path must be writable as a file: checked before the build starts."""
    if out.is_dir():
        raise _UsageError(f"hlc build: -o {out}: is a folder (give the executable's file name)")
    if not out.parent.is_dir():
        raise _UsageError(f"hlc build: -o {out}: folder {out.parent} does not exist")


def _build(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    import shutil
    if args.output is not None:
        _check_output(args.output)
    built = _build_exe(args)
    result = built.build
    out = args.output or Path(_file_stem(built.name))
    _check_output(out)
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    try:
        shutil.copyfile(result.exe, tmp)
        os.chmod(tmp, 0o755)
        os.replace(tmp, out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _UsageError(f"hlc build: cannot write {out}: {exc.strerror}") from None
    how = "cache hit" if result.cached else f"compiled in {result.seconds:.1f} s"
    print(f"hlc: {built.name}: {how} -> {out}")
    if args.keep_c:
        print(f"hlc: C sources in {args.keep_c}")
    return EXIT_OK, list(built.warnings)


def _simulate(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    import subprocess
    from hlc.diagnostics import error
    built = _build_exe(args)
    result = built.build
    out = args.output or Path(f"{_file_stem(built.name)}_res.csv")
    cmd = [str(result.exe), "-o", str(out)]
    for flag, value in (("--stop-time", args.stop_time), ("--interval", args.interval),
                        ("--tolerance", args.tolerance)):
        if value is not None:
            cmd += [flag, repr(value)]
    for assignment in args.param:
        cmd += ["-p", assignment]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(proc.stdout)
    if proc.returncode == 0:
        sys.stderr.write(proc.stderr)  # warnings of the run
        print(f"hlc: result: {out.resolve()}")
        return EXIT_OK, list(built.warnings)
    lines = [ln.removeprefix("hlc: error: ") for ln in proc.stderr.strip().splitlines()]
    if proc.returncode == 2:  # bad -p / option values: the executable's message says which
        raise _UsageError("hlc simulate: " + "\n".join(lines))
    hints = [ln.strip().removeprefix("hint: ") for ln in lines[1:] if ln.strip().startswith("hint:")]
    notes = [ln.strip() for ln in lines[1:] if not ln.strip().startswith(("hint:", "hlc: note:"))]
    if out.exists():
        hints.append(f"rows computed before the failure are in {out}")
    raise error("E604", lines[0] if lines else f"the simulation failed (exit {proc.returncode})",
                None, notes=notes, help="; ".join(hints) or None)


def _doc(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc.doc import LIBRARY, render
    for path in args.paths:
        if not path.exists():
            raise _UsageError(f"hlc doc: {path}: no such file or folder")
    text = render(args.paths or [LIBRARY], args.package)
    if args.output:
        args.output.write_text(text)
    else:
        sys.stdout.write(text)
    return EXIT_OK, []


def _explain(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    code = args.code.upper()
    if code not in CODES:
        raise _UsageError(f"hlc explain: unknown code {args.code!r}")
    print(f"{code}: {CODES[code]}")
    return EXIT_OK, []


def _kpd(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc.kpd import cli as kpd_cli
    return kpd_cli.run(args), []


def _fmu(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc.fmu import cli as fmu_cli
    if not args.file.is_file():
        raise _UsageError(f"hlc fmu: {args.file}: no such file")
    try:
        return fmu_cli.run(args), []
    except fmu_cli.UsageError as exc:
        raise _UsageError(str(exc)) from None


def _campaign(args: argparse.Namespace) -> tuple[int, list[Diagnostic]]:
    from hlc.campaign import cli as campaign_cli
    return campaign_cli.run(args), []


COMMANDS: dict[str, Callable[[argparse.Namespace], tuple[int, list[Diagnostic]]]] = {
    "check": _check, "emit": _emit, "explain": _explain, "build": _build, "simulate": _simulate,
    "doc": _doc, "kpd": _kpd, "campaign": _campaign, "fmu": _fmu,
}


def _report(diags: list[Diagnostic], fmt: str) -> None:
    if not diags:
        return
    if fmt == "json":
        print(to_json(diags), file=sys.stderr)
    else:
        for d in diags:
            print(render_text(d), file=sys.stderr)


def run(argv: list[str]) -> int:
    """Run one command in this thread; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    fmt = getattr(args, "diagnostics", "text")
    try:
        code, warnings = COMMANDS[args.command](args)
        _report(warnings, fmt)
        return code
    except HlcError as exc:
        _report(list(exc.diagnostics), fmt)
        return EXIT_MODEL
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        return EXIT_USAGE
    except RecursionError:
        from hlc.diagnostics import Diagnostic as D
        _report([D("E107", "the model is nested too deeply to process", None)], fmt)
        return EXIT_MODEL
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # a bug in hlc, not in the model
        if os.environ.get("HLC_DEBUG"):
            raise
        print(f"hlc: internal error: {type(exc).__name__}: {exc}\n"
              "  this is a bug in hlc; set HLC_DEBUG=1 for a traceback", file=sys.stderr)
        return EXIT_INTERNAL


def main(argv: list[str] | None = None) -> int:
    """Entry point: runs the command in a thread with a large stack (deep models recurse).

    As the process's own entry (no `argv`: the `hlc` script, ``python -m hlc``) it ends the
    process itself once the command is done, without tearing down the interpreter: freeing
    a large model's millions of objects one by one took the 1,000-segment chain's `hlc
    build` 0.9 s after its work was done.  Every file is closed and every output flushed by
    then (the commands use context managers; campaign databases autocommit)."""
    process_entry = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    result = [EXIT_INTERNAL]
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 20000))
    old = threading.stack_size()
    threading.stack_size(512 * 1024 * 1024)
    try:
        worker = threading.Thread(target=lambda: result.__setitem__(0, run(argv)))
        worker.start()
        worker.join()
    finally:
        threading.stack_size(old)
    if process_entry:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # a closed pipe: nothing more to say
                pass
        os._exit(result[0])
    return result[0]


if __name__ == "__main__":
    sys.exit(main())
