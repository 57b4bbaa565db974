"""`hlc campaign run`: build the topology once, write the campaign folder, run every case.

The folder (the contract hlc/campaign/report.py reads, docs/campaigns.md):

    DIR/manifest.json          versions, flags, timings, sha256 of every input and result,
                               per-case status; "complete": true only when every case ran
    DIR/campaign.json          the expanded campaign: cases (as case.json) and report plots
    DIR/inputs/                copies of the model input file, the topology model, the library
                               and the KPD records used (kpd_records.json)
    DIR/bin/model              the one executable of the campaign
    DIR/cases/<case>/          case.json, params.json (resolved parameters), provenance.json,
                               model (a hard link to bin/model), run.sh (the exact command),
                               result.csv, result.mat, log.txt, summary.json (written last)

A case folder alone reproduces its case (`sh run.sh`). A run into an existing folder of the
same campaign resumes: cases with a summary whose results still match their hashes are kept,
the others are run again. Everything is checked (model input, KPD, parameters, signals) and
the model built before the folder is touched, so bad input leaves nothing behind; the
manifest is written atomically and says "complete": false until the last case is done.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

from hlc import __version__
from hlc.campaign.cases import Case, ModelInfo, bind, expand
from hlc.campaign.measures import evaluate
from hlc.campaign.model_input import CampaignError, ModelInput, load

MANIFEST_FORMAT = "hlc-campaign/1"
RESULT_FILES = ("result.csv", "result.mat")  # compared bit for bit by a rerun


@dataclass
class RunReport:
    folder: Path
    ran: list[str]
    kept: list[str]
    failed: list[str]
    artifact: str = "exe"  # "fmu": the cases were written as FMUs, not run


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (a reader never sees half a file)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n")
    os.replace(tmp, path)


def open_kpd(mi: ModelInput, db: str | None):
    from hlc.kpd import KpdError, open_repository
    location = db if db is not None else (None if mi.kpd_source in (None, "default")
                                          else mi.kpd_source)
    try:
        return open_repository(location)
    except KpdError as exc:
        raise CampaignError(f"KPD database: {exc}", mi.path) from None


def model_info(build) -> ModelInfo:
    """Parameters and variables of a build (its shared library, loaded in this process)."""
    from hlc.api import CompiledModel
    m = CompiledModel(build)
    return ModelInfo(dict(m.parameters), frozenset(m.dependent_parameters),
                     frozenset(m.variables))


def prepare(mi: ModelInput, db: str | None) -> tuple[Any, int, Any, list[Case], ModelInfo]:
    """Build the model and resolve every case; raises CampaignError before any file is
    written."""
    from hlc.driver import build_model
    if not mi.topology.is_file():
        raise CampaignError(f"topology model '{mi.topology}' does not exist", mi.path)
    repo = open_kpd(mi, db)
    revision = mi.kpd_revision if mi.kpd_revision is not None else repo.head()
    if revision is None or revision > (repo.head() or 0):
        raise CampaignError(f"KPD revision {mi.kpd_revision} does not exist in "
                            f"{repo.location} (head: {repo.head()})", mi.path)
    built = build_model(mi.topology, mi.model)
    info = model_info(built.build)
    for inst in mi.equipment:
        if f"{inst}.kpd" not in info.parameters and not any(
                p.startswith(inst + ".") for p in info.parameters):
            raise CampaignError(f"equipment '{inst}' is not an instance of the topology model",
                                mi.path)
    cases = expand(mi)
    for case in cases:
        bind(case, mi, repo, revision, info)
    return repo, revision, built, cases, info


def run_campaign(path: Path, out: Path | None = None, *, jobs: int = 0,
                 scheduler: str | None = None, db: str | None = None,
                 progress: bool = True, report: bool = True) -> RunReport:
    """Run the campaign of model input file `path` into folder `out` (see module docstring)."""
    t0 = time.monotonic()
    mi = load(path)
    folder = out if out is not None else path.parent / f"{mi.name}.campaign"
    repo, revision, built, cases, info = prepare(mi, db)
    t_build = time.monotonic() - t0
    _check_folder(folder, mi)
    manifest = _layout(folder, mi, repo, revision, built, cases)
    manifest["timings"]["build_s"] = round(t_build, 3)
    pending = [c.name for c in cases if not _finished(folder, manifest, c.name)]
    kept = [c.name for c in cases if c.name not in pending]
    for name in kept:
        manifest["cases"][name]["kept"] = True
    write_json(folder / "manifest.json", manifest)
    t1 = time.monotonic()
    if mi.build["artifact"] == "fmu":  # an FMU of every case instead of running it
        from hlc.fmu.campaign import write_case_fmus
        write_case_fmus(folder, mi, manifest, [c for c in cases if c.name in pending])
    else:
        _execute(folder, manifest, pending, jobs, scheduler, progress)
    manifest["timings"]["run_s"] = round(time.monotonic() - t1, 3)
    manifest["timings"]["total_s"] = round(time.monotonic() - t0, 3)
    manifest["complete"] = all(c["status"] in ("ok", "failed")
                               for c in manifest["cases"].values())
    write_json(folder / "manifest.json", manifest)
    if report:
        from hlc.campaign.report import write_report
        write_report(folder)
    failed = [n for n, c in manifest["cases"].items() if c["status"] == "failed"]
    return RunReport(folder, pending, kept, failed, mi.build["artifact"])


def _check_folder(folder: Path, mi: ModelInput) -> None:
    """The output folder must be new, empty or a folder of this same campaign, and writable."""
    if folder.exists() and not folder.is_dir():
        raise CampaignError(f"output '{folder}' exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()):
        man = folder / "manifest.json"
        if not man.is_file():
            raise CampaignError(f"output folder '{folder}' is not empty and holds no campaign "
                                "(choose another -o)")
        try:
            old = json.loads(man.read_text())
        except (OSError, ValueError):
            raise CampaignError(f"{man}: unreadable manifest; remove the folder to start "
                                "again") from None
        if old.get("campaign") != mi.name:
            raise CampaignError(f"output folder '{folder}' holds campaign "
                                f"'{old.get('campaign')}', not '{mi.name}'")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise CampaignError(f"cannot write to output folder '{folder}': "
                            f"{exc.strerror}") from None


def _layout(folder: Path, mi: ModelInput, repo, revision: int, built,
            cases: list[Case]) -> dict[str, Any]:
    """Write inputs, executable and case folders; return the manifest (not yet written)."""
    from hlc.codegen import find_toolchain
    from hlc.kpd import records_used, to_json
    old = _old_manifest(folder)
    inputs = folder / "inputs"
    if inputs.exists():
        shutil.rmtree(inputs)
    (inputs / "model").mkdir(parents=True)
    shutil.copy2(mi.path, inputs / mi.path.name)
    shutil.copy2(mi.topology, inputs / "model" / mi.topology.name)
    from hlc.driver import _library_dir
    shutil.copytree(_library_dir(), inputs / "library",
                    ignore=shutil.ignore_patterns("__pycache__"))
    used = records_used(repo, [b for c in cases for b in c.kpd.values()])
    (inputs / "kpd_records.json").write_text(to_json(used))
    (folder / "bin").mkdir(exist_ok=True)
    exe = folder / "bin" / "model"
    if not exe.exists() or sha256(exe) != sha256(built.build.exe):
        tmp = exe.with_name("model.tmp")
        shutil.copy2(built.build.exe, tmp)
        os.replace(tmp, exe)
    version = subprocess.run([str(exe), "--version"], capture_output=True, text=True).stdout
    sundials = version.rsplit("SUNDIALS", 1)[-1].strip() if "SUNDIALS" in version else "unknown"
    spec = {"name": mi.name, "cases": [c.describe() for c in cases],
            "report": {"plots": mi.plots}}
    write_json(folder / "campaign.json", spec)
    manifest: dict[str, Any] = {
        "format": MANIFEST_FORMAT, "campaign": mi.name, "complete": False,
        "hlc": __version__, "compiler": find_toolchain().identity, "sundials": sundials,
        "flags": {"model": built.build.key, "cflags": os.environ.get("HLC_CFLAGS", "")},
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "kpd": {"location": str(repo.location), "revision": revision},
        "builds": 1, "build_cached": built.source_hit, "timings": {},
        "inputs": {str(p.relative_to(folder)): sha256(p)
                   for p in sorted(inputs.rglob("*")) if p.is_file()},
        "executable": {"bin/model": sha256(exe)},
        "cases": {},
    }
    for case in cases:
        entry = old.get("cases", {}).get(case.name, {})
        status = entry.get("status", "pending")
        case_dir = folder / "cases" / case.name
        params = case_dir / "params.json"
        changed = not params.is_file() or json.loads(params.read_text()) != case.params
        if changed or entry.get("executable") != manifest["executable"]["bin/model"]:
            status = "pending"
        _write_case(case_dir, case, exe)
        manifest["cases"][case.name] = {"status": status,
                                         "executable": manifest["executable"]["bin/model"],
                                         **({k: entry[k] for k in ("exit_code", "files")
                                             if k in entry} if status != "pending" else {})}
    return manifest


def _old_manifest(folder: Path) -> dict[str, Any]:
    try:
        return json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return {}


def command_of(case: dict[str, Any]) -> list[str]:
    """The executable's command line of a case (relative to its folder)."""
    cmd = ["./model", "--params", "params.json", "--stop-time", repr(case["stop_time"]),
           "--interval", repr(case["interval"]), "--tolerance", repr(case["tolerance"])]
    if case["signals"]:
        cmd += ["--signals", ",".join(case["signals"])]
    return cmd + ["-o", "result.csv", "-o", "result.mat"]


def _write_case(case_dir: Path, case: Case, exe: Path) -> None:
    case_dir.mkdir(parents=True, exist_ok=True)
    desc = case.describe()
    desc["command"] = command_of(desc)
    write_json(case_dir / "case.json", desc)
    write_json(case_dir / "params.json", dict(sorted(case.params.items())))
    write_json(case_dir / "provenance.json", dict(sorted(case.provenance.items())))
    model = case_dir / "model"
    model.unlink(missing_ok=True)
    try:
        os.link(exe, model)
    except OSError:
        shutil.copy2(exe, model)
    quoted = " ".join(f"'{a}'" for a in desc["command"])
    (case_dir / "run.sh").write_text(
        "#!/bin/sh\n"
        f"# Case {case.name} of campaign folder ../..: reproduces result.csv and result.mat.\n"
        f"cd \"$(dirname \"$0\")\" && exec {quoted}\n")
    (case_dir / "run.sh").chmod(0o755)


def _finished(folder: Path, manifest: dict[str, Any], name: str) -> bool:
    """A case counts as done when its summary exists and its results match their hashes."""
    entry = manifest["cases"][name]
    case_dir = folder / "cases" / name
    if entry["status"] not in ("ok", "failed") or not (case_dir / "summary.json").is_file():
        return False
    files = entry.get("files", {})
    return bool(files) and all((case_dir / f).is_file() and sha256(case_dir / f) == h
                               for f, h in files.items())


def execute_case(case_dir: str) -> dict[str, Any]:
    """Run one case folder (also on a Dask worker): the executable, then its figures and
    checks. Returns the summary (also written to summary.json, last)."""
    d = Path(case_dir)
    case = json.loads((d / "case.json").read_text())
    for f in (*RESULT_FILES, "summary.json", "log.txt"):
        (d / f).unlink(missing_ok=True)
    t0 = time.monotonic()
    with (d / "log.txt").open("w") as log:
        try:
            code = subprocess.run(case["command"], cwd=d, stdout=log,
                                  stderr=subprocess.STDOUT).returncode
        except OSError as exc:  # a missing or unexecutable ./model: the case fails, logged
            log.write(f"hlc: error: cannot run {case['command'][0]}: {exc.strerror}\n")
            code = 127
    wall = time.monotonic() - t0
    summary: dict[str, Any] = {"status": "ok" if code == 0 else "failed",
                               "exit_code": code, "wall_time": round(wall, 3)}
    summary.update(evaluate(d / "result.csv", case))
    summary["files"] = {f: sha256(d / f) for f in RESULT_FILES if (d / f).is_file()}
    write_json(d / "summary.json", summary)
    return summary


def _execute(folder: Path, manifest: dict[str, Any], pending: list[str], jobs: int,
             scheduler: str | None, progress: bool) -> None:
    if not pending:
        return
    dirs = {name: str(folder / "cases" / name) for name in pending}

    def done(name: str, summary: dict[str, Any]) -> None:
        manifest["cases"][name].update(status=summary["status"],
                                       exit_code=summary["exit_code"], files=summary["files"])
        write_json(folder / "manifest.json", manifest)

    with _progress(progress, len(pending)) as advance:
        if scheduler:
            _execute_dask(scheduler, dirs, done, advance)
            return
        workers = jobs if jobs > 0 else (os.cpu_count() or 1)
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(execute_case, d): name for name, d in dirs.items()}
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
                advance(futures[fut])


def _execute_dask(address: str, dirs: dict[str, str], done: Callable, advance: Callable) -> None:
    try:
        from distributed import Client, as_completed as dask_completed
        client = Client(address, timeout=30)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CampaignError(f"cannot connect to the Dask scheduler at '{address}': {exc}") \
            from None
    try:
        names = list(dirs)
        stamp = time.time_ns()  # unique task keys: a rerun of the same case is a new task
        futures = client.map(execute_case, [dirs[n] for n in names],
                             key=[f"hlc-{n}-{stamp}" for n in names], pure=False)
        index = {f.key: n for f, n in zip(futures, names)}
        for fut in dask_completed(futures):
            done(index[fut.key], fut.result())
            advance(index[fut.key])
    finally:
        client.close()


class _progress:
    """A rich progress bar on stderr (plain lines when not a terminal), or nothing."""

    def __init__(self, enabled: bool, total: int):
        self.enabled, self.total = enabled, total

    def __enter__(self) -> Callable[[str], None]:
        if not self.enabled:
            return lambda name: None
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
        console = Console(stderr=True)
        self.bar = Progress("[progress.description]{task.description}", BarColumn(),
                            MofNCompleteColumn(), TimeElapsedColumn(), console=console,
                            disable=not console.is_terminal)
        self.bar.__enter__()
        task = self.bar.add_task("cases", total=self.total)
        plain = not console.is_terminal
        count = [0]

        def advance(name: str) -> None:
            count[0] += 1
            self.bar.update(task, advance=1, description=name)
            if plain:
                console.print(f"hlc: case {count[0]}/{self.total} done: {name}")
        return advance

    def __exit__(self, *exc: object) -> None:
        if self.enabled:
            self.bar.__exit__(None, None, None)
