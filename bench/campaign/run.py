"""Campaign throughput (issue 6): cases per minute for 1, 2 and 4 workers.

Runs the test campaign tests/campaign/models/mini.toml with its first procedure widened to a
sweep of N cases (temperatures x value types), into a fresh folder per worker count, on a
private KPD database; the build is warmed up first so the figures are run time only (the
build time is printed separately).

    .venv/bin/python bench/campaign/run.py [--workers 1 2 4] [--stop-time 0.6]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "tests" / "campaign" / "models"

SWEEP = """[[procedure]]
name = "sweep"
stop_time = {stop}
temperature = [-55, -40, -20, 0, 20, 40, 70]
value_type = ["nominal", "min", "max", "worst"]
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--stop-time", type=float, default=0.6)
    args = ap.parse_args()
    from hlc.campaign.run import run_campaign
    with tempfile.TemporaryDirectory(prefix="hlc-bench-campaign-") as tmp:
        d = Path(tmp)
        os.environ["HLC_KPD_DB"] = str(d / "kpd.sqlite")
        shutil.copy(MODELS / "MiniLine.hlm", d / "MiniLine.hlm")
        head = (MODELS / "mini.toml").read_text().split("[[procedure]]")[0]
        (d / "bench.toml").write_text(head + SWEEP.format(stop=args.stop_time))
        t0 = time.monotonic()
        run_campaign(d / "bench.toml", d / "warm", jobs=2, progress=False, report=False)
        print(f"first run (build + 28 cases, 2 workers): {time.monotonic() - t0:.1f} s")
        print("| workers | cases | total [s] | of it running cases [s] | cases per minute (run) |")
        print("|---|---|---|---|---|")
        for w in args.workers:
            t0 = time.monotonic()
            r = run_campaign(d / "bench.toml", d / f"w{w}", jobs=w, progress=False,
                             report=False)
            wall = time.monotonic() - t0
            import json
            run_s = json.loads((d / f"w{w}" / "manifest.json").read_text())["timings"]["run_s"]
            print(f"| {w} | {len(r.ran)} | {wall:.2f} | {run_s:.2f} | "
                  f"{60 * len(r.ran) / run_s:.0f} |")


if __name__ == "__main__":
    main()
