"""`hlc campaign init`: the equipment instances of a topology model, bound to their KPD.

An equipment instance is any component with a String parameter `kpd` (HighLift.Equipment
models have one; the KPD record it names). Its class is the library class that declares that
parameter (one class per file in library/HighLift/Equipment), or the KPD database's class of
the record for equipment defined elsewhere.
"""

from __future__ import annotations

from pathlib import Path

from hlc.campaign.model_input import CampaignError, write_init
from hlc.ir.expr import Str


def equipment_of(flat) -> dict[str, tuple[str, str | None]]:
    """instance -> (KPD name, class from the declaring file or None)."""
    out: dict[str, tuple[str, str | None]] = {}
    for v in flat.variables:
        if v.name.endswith(".kpd") and v.type == "String" and isinstance(v.binding, Str):
            file = Path(v.span.file) if v.span else None
            cls = file.stem if file is not None and file.parent.name == "Equipment" else None
            out[v.name[:-len(".kpd")]] = (v.binding.value, cls)
    return out


def init_campaign(topology: Path, aircraft: str, output: Path, *, model: str | None = None,
                  name: str | None = None, temperature: float = 20.0, db: str | None = None,
                  force: bool = False, lib_dirs: list[Path] | None = None) -> Path:
    from hlc.driver import front_end
    from hlc.kpd import KpdError, open_repository, resolve
    if output.exists() and not force:
        raise CampaignError(f"'{output}' exists (use --force to overwrite)")
    if not topology.is_file():
        raise CampaignError(f"topology model '{topology}' does not exist")
    flat = front_end(topology, model, lib_dirs).flat
    found = equipment_of(flat)
    if not found:
        raise CampaignError(f"{topology}: no equipment instance (no component with a `kpd` "
                            "parameter)")
    try:
        repo = open_repository(db)
    except KpdError as exc:
        raise CampaignError(f"KPD database: {exc}") from None
    revision = repo.head()
    names = {v.name for v in flat.variables if v.variability == "parameter"}
    equipment = {}
    for inst, (kpd, cls) in sorted(found.items()):
        try:
            bound = resolve(repo, aircraft, kpd, temperature, "nominal", revision,
                            equipment_class=cls)
        except KpdError as exc:
            raise CampaignError(f"{topology}: equipment '{inst}' (KPD '{kpd}'): {exc}") from None
        cls = cls or next(iter(bound.values())).records[0].equipment_class
        equipment[inst] = (cls, kpd, {p: b.value for p, b in bound.items()
                                      if f"{inst}.{p}" in names})
    write_init(output, name=name or topology.stem, aircraft=aircraft, topology=topology,
               model=model, kpd_source="default" if db is None else str(db),
               kpd_revision=revision, temperature=temperature, equipment=equipment)
    return output
