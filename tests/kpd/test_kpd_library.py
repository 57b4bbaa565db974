"""One naming scheme: the definitions are the library's parameters, and the +20 degC nominal
KPD are the library defaults."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hlc.kpd import CLASS_OF_TYPE, CLASSES, DEFINITIONS, resolve
from hlc.kpd.labels import LABELS
from hlc.kpd.repository import seed_bytes
from hlc.kpd.schema import NOT_USED, definition

from .library_params import EQUIPMENT, library_parameters

ROOT = Path(__file__).resolve().parents[2]

# Library defaults that disagree with the data set (reported to the lead, library not edited):
# the data-set labels give rounded reference speeds (268, 43, 429 rpm), the library the exact
# ones (28.06 rad/s = 267.95 rpm, 4.488 rad/s = 42.86 rpm, 44.88 rad/s = 428.6 rpm).
KNOWN_DISAGREEMENTS = {("GRA", "GRA-I", "w_nom"), ("DGB", "DGB", "w_drag_low"),
                       ("DGB", "DGB", "w_nom")}


def test_every_equipment_file_is_a_class_and_back():
    files = {p.stem for p in EQUIPMENT.glob("*.hlm")} - {"package"}
    assert files == set(CLASSES)
    assert set(CLASS_OF_TYPE.values()) == set(CLASSES)
    assert set(LABELS) == set(CLASSES)


@pytest.mark.parametrize("cls", CLASSES)
def test_definitions_are_library_parameters_with_their_units(cls):
    _, params = library_parameters(cls)
    for d in (d for d in DEFINITIONS if d.equipment_class == cls):
        if d.in_library:
            assert d.parameter in params, f"{cls}.{d.parameter} is not a library parameter"
            assert params[d.parameter][0] == d.si_unit, (cls, d.parameter)
            assert NOT_USED not in d.full_description
        else:
            assert d.parameter not in params, f"{cls}.{d.parameter} is in the library"
            assert d.full_description.endswith(NOT_USED)
        assert d.adverse in ("max", "min", "none")


def test_every_label_names_defined_parameters():
    for cls, table in LABELS.items():
        for names in table.values():
            for name in names:
                assert definition(cls, name) is not None, (cls, name)


def test_packaged_data_set_is_the_example_copy():
    assert seed_bytes() == (ROOT / "examples" / "kpd" / "lrx350_kpd.json").read_bytes()


def test_nominal_at_20_degC_reproduces_every_library_default(seeded):
    compared, disagree = 0, set()
    for cls in CLASSES:
        kpd, params = library_parameters(cls)
        bounds = resolve(seeded, "LRX-350", kpd, 20.0, "nominal")
        assert bounds, cls
        for p, b in bounds.items():
            unit, default = params.get(p, (None, None))
            if p not in params:
                assert not definition(cls, p).in_library, (cls, p)
                continue
            assert default is not None, (cls, p)
            assert unit == b.unit
            compared += 1
            if not math.isclose(b.value, default, rel_tol=1e-9):
                disagree.add((cls, kpd, p))
                assert b.unit == "rad/s"  # only rounded label speeds disagree, by < 0.5 rpm
                assert abs(b.value - default) * 60 / (2 * math.pi) < 0.5, (cls, p)
    assert disagree == KNOWN_DISAGREEMENTS
    assert compared >= 100


def test_reference_speeds_come_from_the_labels(seeded):
    vdhm = resolve(seeded, "LRX-350", "VDHM", 20.0)
    assert vdhm["w_drag_low"].value == pytest.approx(600 * 2 * math.pi / 60, rel=1e-15)
    assert vdhm["w_nom"].value == pytest.approx(6000 * 2 * math.pi / 60, rel=1e-15)
    gra_o = resolve(seeded, "LRX-350", "GRA-O", -55.0)
    assert gra_o["w_nom"].value == pytest.approx(268 * 2 * math.pi / 60)
    assert "w_nom" not in resolve(seeded, "LRX-350", "SB", 20.0)  # no speed in the SB labels


def test_the_documentation_holds_the_current_definitions():
    from hlc.kpd.schema import definitions_markdown
    assert definitions_markdown() in (ROOT / "docs" / "kpd.md").read_text()


@pytest.mark.parametrize("value, unit, si", [
    (268, "rpm", 268 * 2 * math.pi / 60), (0.12, "deg", 0.12 * math.pi / 180),
    (3.03, "MNm/rad", 3.03e6), (22, "kNm", 22000), (340, "bar", 3.4e7), (9, "cm3/rev", 9e-6),
    (30, "L/min", 5e-4), (10, "ms", 0.01), (2.5, "mH", 2.5e-3), (5, "%", 0.05),
])
def test_unit_conversions(value, unit, si):
    from hlc.kpd import to_si
    assert to_si(value, unit) == pytest.approx(si, rel=1e-15)
