"""FMUs of a campaign's test cases (`[build] artifact = "fmu"` in the model input file).

The topology is exported once to ``DIR/bin/<id>.fmu``; every pending case then gets
``DIR/cases/<case>/<id>.fmu``: the same binary with the case's resolved parameters
(params.json) as resources/parameters.json and as start values, and the case's stop time,
interval and tolerance as the default experiment.  The case's summary.json records the FMU
and its sha256 (so a resumed run keeps it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hlc.campaign.cases import Case
from hlc.campaign.model_input import CampaignError, ModelInput
from hlc.campaign.run import sha256, write_json
from hlc.fmu.model_description import Experiment
from hlc.fmu.package import export, with_parameters


def write_case_fmus(folder: Path, mi: ModelInput, manifest: dict[str, Any],
                    cases: list[Case]) -> None:
    """Write the FMU of every case in `cases` and mark it done in `manifest` (written)."""
    bin_dir = folder / "bin"
    bin_dir.mkdir(exist_ok=True)
    base = export(mi.topology, mi.model, output=bin_dir / "model.fmu", fmi=mi.build["fmi"],
                  kind=mi.build["kind"])
    named = bin_dir / f"{base.identifier}.fmu"
    base.path.replace(named)
    manifest["fmu"] = {f"bin/{named.name}": sha256(named), "fmi": mi.build["fmi"],
                       "kind": mi.build["kind"]}
    for case in cases:
        case_dir = folder / "cases" / case.name
        out = case_dir / named.name
        p = case.procedure
        try:
            with_parameters(named, out, case.params,
                            Experiment(0.0, p.stop_time, p.tolerance, p.interval))
        except ValueError as exc:
            raise CampaignError(f"case {case.name}: {exc}", mi.path) from None
        files = {out.name: sha256(out)}
        write_json(case_dir / "summary.json", {"status": "ok", "exit_code": 0,
                                               "artifact": out.name, "files": files})
        manifest["cases"][case.name].update(status="ok", exit_code=0, files=files)
    write_json(folder / "manifest.json", manifest)
