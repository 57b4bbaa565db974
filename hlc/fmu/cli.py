"""`hlc fmu FILE [-m MODEL] [--fmi 2|3] [--kind cs|me|both] [-o NAME.fmu]` (docs/fmu.md).

Problems in the model are diagnostics (exit 1, via hlc.cli); bad options are usage errors
(exit 2).  No traceback.
"""

from __future__ import annotations

import argparse
from pathlib import Path


class UsageError(Exception):
    """Bad options of `hlc fmu` (hlc.cli prints the message and exits 2)."""


def register(sub, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("fmu", parents=[common], help="export a Functional Mock-up Unit (FMI 2/3)",
                       description="Build an FMU from the model: modelDescription.xml, the C "
                       "sources and a Linux x86-64 binary with CVODE linked in (co-simulation "
                       "with events inside the step, model exchange with the model's zero "
                       "crossings). Top-level inputs and outputs become FMU inputs and outputs; "
                       "parameters are tunable before initialization.")
    p.add_argument("file", type=Path)
    p.add_argument("-m", "--model", help="model to export (default: the file's only model)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version (default 2)")
    p.add_argument("--kind", choices=("cs", "me", "both"), default="cs",
                   help="co-simulation, model exchange or both (default: cs)")
    p.add_argument("-o", "--output", type=Path, metavar="NAME.fmu",
                   help="FMU to write (default: ./<model identifier>.fmu)")


def run(args: argparse.Namespace) -> int:
    """Export; returns 0 (problems are raised: HlcError for the model, UsageError)."""
    from hlc.fmu.package import export
    if args.output is not None and args.output.suffix != ".fmu":
        raise UsageError(f"hlc fmu: -o {args.output}: the file name must end in .fmu")
    if args.output is not None and not args.output.parent.is_dir():
        raise UsageError(f"hlc fmu: -o {args.output}: no such folder {args.output.parent}")
    try:
        result = export(args.file, args.model, args.lib, output=args.output, fmi=args.fmi,
                        kind=args.kind)
    except OSError as exc:  # e.g. the output folder is not writable
        raise UsageError(f"hlc fmu: {exc.filename or args.output}: {exc.strerror}") from None
    kinds = {"cs": "co-simulation", "me": "model exchange", "both": "co-simulation and model "
             "exchange"}[args.kind]
    print(f"hlc: {result.model}: FMI {args.fmi}.0 {kinds} -> {result.path}")
    return 0
