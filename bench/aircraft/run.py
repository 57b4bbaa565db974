"""Build and simulation cost of the LRX-350 aircraft (examples/aircraft.hlm) and its seed
campaign (examples/campaigns/seed.toml), for bench/README.md (issue 7).

    .venv/bin/python bench/aircraft/run.py                 # build (cold, cached) + the campaign
    .venv/bin/python bench/aircraft/run.py --build-only
    .venv/bin/python bench/aircraft/run.py --campaign-dir out/seed.campaign   # table of a run

Cold: the whole pipeline and the C build into an empty cache (XDG_CACHE_HOME in a temporary
folder). Cached: `hlc build` again (the source cache serves it). Then the seed campaign runs
with -j 1 (one case at a time, so the wall times are per case and not shared) and the table
lists every case's steps, events and solver wall time from its log.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples" / "aircraft.hlm"
SEED = ROOT / "examples" / "campaigns" / "seed.toml"
HLC = [sys.executable, "-m", "hlc"]
SUMMARY = re.compile(r"done at t = ([\d.e+-]+): steps (\d+), rhs evals (\d+), jacobian evals "
                     r"(\d+), events (\d+) \((\d+) state, (\d+) time\).* wall ([\d.]+) s")


def timed(cmd: list[str], env: dict[str, str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout}{proc.stderr}")
    return time.perf_counter() - t0, proc.stdout + proc.stderr


def build_times() -> None:
    with tempfile.TemporaryDirectory(prefix="hlc-aircraft-") as tmp:
        env = {**os.environ, "XDG_CACHE_HOME": tmp}
        exe = str(Path(tmp) / "aircraft")
        cold, _ = timed(HLC + ["build", str(MODEL), "-o", exe], env)
        cached, _ = timed(HLC + ["build", str(MODEL), "-o", exe], env)
        _, check = timed(HLC + ["check", str(MODEL)], env)
        _, structure = timed(HLC + ["emit", "structure", str(MODEL)], env)
    states = re.search(r"(\d+) states", structure.splitlines()[0])
    print(f"cold build {cold:.1f} s, cached build {cached:.2f} s")
    print(check.strip().splitlines()[0])
    print(f"states: {states.group(1) if states else '?'}")


def campaign_table(folder: Path) -> None:
    print("| case | simulated s | steps | events (state) | solver wall s |")
    print("|---|---|---|---|---|")
    for case in sorted((folder / "cases").iterdir()):
        log = case / "log.txt"
        m = SUMMARY.search(log.read_text()) if log.is_file() else None
        if not m:
            print(f"| {case.name} | (no summary line) | | | |")
            continue
        t, steps, _rhs, _jac, events, state, _time, wall = m.groups()
        print(f"| {case.name} | {float(t):g} | {steps} | {events} ({state}) | {wall} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build-only", action="store_true")
    ap.add_argument("--campaign-dir", type=Path, help="only print the table of this folder")
    ap.add_argument("-j", "--jobs", type=int, default=1)
    args = ap.parse_args()
    if args.campaign_dir:
        campaign_table(args.campaign_dir)
        return
    build_times()
    if args.build_only:
        return
    with tempfile.TemporaryDirectory(prefix="hlc-seed-") as tmp:
        out = Path(tmp) / "seed.campaign"
        wall, _ = timed(HLC + ["campaign", "run", str(SEED), "-o", str(out), "-j",
                               str(args.jobs), "-q"], dict(os.environ))
        print(f"seed campaign: {wall:.0f} s wall with -j {args.jobs}")
        campaign_table(out)


if __name__ == "__main__":
    main()
