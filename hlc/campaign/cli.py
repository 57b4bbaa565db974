"""`hlc campaign {init,run,rerun,report}`: the command line of test campaigns (docs/campaigns.md).

Errors are printed as ``hlc: error: FILE:LINE: key.path: message`` and exit 1 (bad input) or 2
(bad usage); never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hlc.campaign.model_input import CampaignError


def register(sub, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("campaign", help="KPD-bound test campaigns: init, run, rerun, report",
                       description="Test campaigns: a model input file (TOML) binds the KPD "
                       "of every equipment instance and defines test procedures; `run` builds "
                       "the model once and runs every case into one reproducible folder.")
    cs = p.add_subparsers(dest="campaign_command", required=True, parser_class=type(p))
    init = cs.add_parser("init", parents=[common], help="write a model input file for a topology",
                         description="List the equipment instances of a topology model (every "
                         "component with a `kpd` parameter) with their class, KPD record and "
                         "bound parameter set, in a new model input file.")
    init.add_argument("--aircraft", required=True, help="aircraft of the KPD records (LRX-350)")
    init.add_argument("--topology", required=True, type=Path, help="the topology model (.hlm)")
    init.add_argument("-m", "--model", help="model in the topology file (default: its only one)")
    init.add_argument("-o", "--output", type=Path, default=Path("campaign.toml"),
                      help="model input file to write (default: campaign.toml)")
    init.add_argument("--name", help="campaign name (default: the topology file's name)")
    init.add_argument("--temperature", type=float, default=20.0,
                      help="temperature of the listed parameter sets [degC] (default 20)")
    init.add_argument("--db", help="KPD database (default: $HLC_KPD_DB or the user database)")
    init.add_argument("--force", action="store_true", help="overwrite an existing file")
    run = cs.add_parser("run", parents=[common], help="build once and run every test case",
                        description="Build the topology once, resolve every case's parameters "
                        "and run the cases in parallel into one folder (resumes an interrupted "
                        "run of the same campaign), then write the report.")
    run.add_argument("file", type=Path, help="model input file (.toml)")
    run.add_argument("-o", "--output", type=Path, help="campaign folder (default: "
                     "<name>.campaign next to the file)")
    run.add_argument("-j", "--jobs", type=int, default=0, help="parallel cases (default: cores)")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="run the cases on a Dask distributed cluster (tcp://host:port)")
    run.add_argument("--db", help="KPD database (default: the file's [campaign.kpd] source)")
    run.add_argument("--no-report", action="store_true", help="do not write report/")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    rerun = cs.add_parser("rerun", help="repeat a campaign from its folder, compare bit for bit",
                          description="Run every finished case again from a copy of its folder "
                          "alone and report whether each result is bit-identical (exit 1 if "
                          "not).")
    rerun.add_argument("folder", type=Path)
    rerun.add_argument("-j", "--jobs", type=int, default=0)
    report = cs.add_parser("report", help="write the campaign report (table, plots, HTML)",
                           description="Write summary.csv, the PNG plots and a self-contained "
                           "report.html for a campaign folder.")
    report.add_argument("folder", type=Path)
    report.add_argument("-o", "--output", type=Path, help="report folder (default: DIR/report)")


def run(args: argparse.Namespace) -> int:
    from hlc.campaign.results import ReportError
    from hlc.diagnostics import HlcError, render_text
    from hlc.kpd import KpdError
    try:
        return _COMMANDS[args.campaign_command](args)
    except CampaignError as exc:
        print(f"hlc: error: {exc}", file=sys.stderr)
        return 1
    except (KpdError, ReportError) as exc:
        for line in str(exc).splitlines():
            print(f"hlc: error: {line}", file=sys.stderr)
        return 1
    except HlcError as exc:
        for d in exc.diagnostics:
            print(render_text(d), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("hlc: interrupted; run the same command again to resume", file=sys.stderr)
        return 130


def _init(args: argparse.Namespace) -> int:
    from hlc.campaign.init import init_campaign
    path = init_campaign(args.topology, args.aircraft, args.output, model=args.model,
                         name=args.name, temperature=args.temperature, db=args.db,
                         force=args.force, lib_dirs=args.lib)
    print(f"hlc: wrote {path}: add test procedures ([[procedure]] tables), then "
          f"`hlc campaign run {path}`")
    return 0


def _run(args: argparse.Namespace) -> int:
    from hlc.campaign.run import run_campaign
    if args.jobs < 0:
        raise CampaignError("-j must be at least 1")
    r = run_campaign(args.file, args.output, jobs=args.jobs, scheduler=args.scheduler,
                     db=args.db, progress=not args.quiet, report=not args.no_report)
    done = "FMU(s) written" if r.artifact == "fmu" else "case(s) run"
    print(f"hlc: campaign {r.folder}: {len(r.ran)} {done}, {len(r.kept)} kept from an "
          f"earlier run, {len(r.failed)} failed")
    if not args.no_report:
        print(f"hlc: report: {(r.folder / 'report' / 'report.html').resolve()}")
    return 1 if r.failed else 0


def _rerun(args: argparse.Namespace) -> int:
    from hlc.campaign.rerun import rerun
    results = rerun(args.folder, args.jobs)
    for c in results:
        state = "identical" if c.identical else "DIFFERENT: " + ", ".join(c.differences)
        print(f"{c.case}: {state}")
    bad = [c for c in results if not c.identical]
    print(f"hlc: {len(results) - len(bad)} of {len(results)} case(s) bit-identical")
    return 1 if bad else 0


def _report(args: argparse.Namespace) -> int:
    from hlc.campaign.report import write_report
    path = write_report(args.folder, args.output)
    print(f"hlc: report: {path.resolve()}")
    return 0


_COMMANDS = {"init": _init, "run": _run, "rerun": _rerun, "report": _report}
