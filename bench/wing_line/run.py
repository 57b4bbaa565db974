"""Simulation cost of examples/wing_line.hlm (a flap transmission line: ~30 stick-slip friction
elements, 80 states, ~30 mixed linear systems of size 9-18).

    .venv/bin/python bench/wing_line/run.py                    # 4 s and 30 s, CSV and MAT
    .venv/bin/python bench/wing_line/run.py --stop 4 --format csv --repeat 3
    .venv/bin/python bench/wing_line/run.py --exe /tmp/wl      # an executable built before

Builds the executable with `hlc build` (cached), runs it for each stop time and result format
and prints the solver's summary (steps, events, rows) with wall and CPU (user + sys) seconds of
the run, best of --repeat. The CPU time is the better figure on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SUMMARY = re.compile(r"steps (\d+), rhs evals (\d+), jacobian evals (\d+), events (\d+) "
                     r"\((\d+) state, (\d+) time\), rows (\d+)")


def run(exe: Path, stop: float, out: Path) -> dict[str, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([str(exe), "--stop-time", str(stop), "-o", str(out)],
                          capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    m = SUMMARY.search(proc.stdout)
    if not m:
        sys.exit(f"no summary line in: {proc.stdout}{proc.stderr}")
    steps, rhs, jac, events, _state, _time, rows = map(int, m.groups())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"steps": steps, "rhs": rhs, "jac": jac, "events": events, "rows": rows,
            "wall": wall, "cpu": cpu, "bytes": out.stat().st_size}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exe", type=Path, help="use this executable instead of building one")
    ap.add_argument("--stop", type=float, nargs="+", default=[4.0, 30.0])
    ap.add_argument("--format", nargs="+", default=["csv", "mat"], choices=["csv", "mat"])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="hlc-wing-line-") as tmp:
        exe = args.exe
        if exe is None:
            exe = Path(tmp) / "wing_line"
            hlc_exe = Path(sys.executable).with_name("hlc")
            subprocess.run([str(hlc_exe), "build", str(ROOT / "examples" / "wing_line.hlm"),
                            "-o", str(exe)], check=True, capture_output=True)
        print(f"| stop s | format | steps | rhs | jac | events | rows | file MB | wall s | "
              f"cpu s |   (load {os.getloadavg()[0]:.1f})")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for stop in args.stop:
            for fmt in args.format:
                out = Path(tmp) / f"r.{fmt}"
                best = min((run(exe, stop, out) for _ in range(args.repeat)),
                           key=lambda r: r["cpu"])
                out.unlink(missing_ok=True)
                print(f"| {stop:g} | {fmt} | {best['steps']} | {best['rhs']} | {best['jac']} | "
                      f"{best['events']} | {best['rows']} | {best['bytes'] / 1e6:.0f} | "
                      f"{best['wall']:.1f} | {best['cpu']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
