"""`hlc campaign rerun DIR`: repeat a campaign from its folder alone and compare bit for bit.

Every finished case is run again from a copy of its folder (its own executable, parameter
file and command line, nothing outside DIR), and its result files are compared with the
sha256 the manifest recorded. The folder itself is not modified.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from hlc.campaign.model_input import CampaignError
from hlc.campaign.run import RESULT_FILES, execute_case, sha256


@dataclass(frozen=True)
class Comparison:
    case: str
    identical: bool
    differences: tuple[str, ...]  # result files whose hash differs (or that are missing)


def rerun(folder: Path, jobs: int = 0) -> list[Comparison]:
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except FileNotFoundError:
        raise CampaignError(f"'{folder}' is not a campaign folder (no manifest.json)") from None
    except (OSError, ValueError) as exc:
        raise CampaignError(f"{folder / 'manifest.json'}: unreadable manifest ({exc})") from None
    cases = {n: c for n, c in manifest.get("cases", {}).items()
             if c.get("status") in ("ok", "failed")}
    if not cases:
        raise CampaignError(f"campaign folder '{folder}' has no finished case to rerun")
    with tempfile.TemporaryDirectory(prefix="hlc-rerun-") as tmp:
        # Copy every case before running any: an executable being written while another
        # thread forks stays open in the child, and exec() of it fails (ETXTBSY).
        for name in sorted(cases):
            shutil.copytree(folder / "cases" / name, Path(tmp) / name,
                            ignore=shutil.ignore_patterns(*RESULT_FILES, "summary.json",
                                                          "log.txt"))

        def one(name: str) -> Comparison:
            dst = Path(tmp) / name
            execute_case(str(dst))
            recorded = cases[name].get("files", {})
            diff = tuple(f for f in RESULT_FILES
                         if f not in recorded or not (dst / f).is_file()
                         or sha256(dst / f) != recorded[f])
            return Comparison(name, not diff, diff)
        with ThreadPoolExecutor(max_workers=jobs or None) as pool:
            return list(pool.map(one, sorted(cases)))
