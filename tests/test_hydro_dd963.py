"""The DD-963 data file: loads in SI, and a corrupt copy is refused naming the file, section and entry."""

from __future__ import annotations

import pytest

from shipcast.paths import model_file
from shipcast.units import FT, LONG_TON_FORCE
from shipcast.hydro.dd963 import VesselDataError, load_dd963

TEXT = model_file("dd963", "dd963.toml").read_text()


def test_shipped_file_loads_in_si():
    d = load_dd963()
    assert d.particulars["length"] == pytest.approx(529 * FT)
    assert d.rigid_body["mass"] == pytest.approx(214 * LONG_TON_FORCE / FT)  # ton·s²/ft -> kg
    assert load_dd963() is d  # cached


@pytest.mark.parametrize("edit, msg", [
    (lambda t: t.replace("[particulars]", "[particulars", 1), "not a valid TOML file"),
    (lambda t: t.replace("[rigid_body]", "[rigid_bodies]", 1), "missing section [rigid_body]"),
    (lambda t: t.replace('beam = { value = 55.0, unit = "ft"', 'beam = { value = nan, unit = "ft"', 1),
     "[particulars] beam: non-finite value"),
    (lambda t: t.replace('beam = { value = 55.0, unit = "ft"', 'beam = { value = 55.0, unit = "furlong"', 1),
     "[particulars] beam"),
    (lambda t: t.replace('beam = { value = 55.0, unit = "ft", ', 'beam = { unit = "ft", ', 1),
     "[particulars] beam: expected a table with 'value' and 'unit'"),
])
def test_corrupt_file_is_refused_naming_the_entry(tmp_path, edit, msg):
    p = tmp_path / "dd963.toml"
    p.write_text(edit(TEXT))
    with pytest.raises(VesselDataError) as exc:
        load_dd963(p)
    assert str(p) in str(exc.value) and msg in str(exc.value), str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(VesselDataError, match="vessel data file not found"):
        load_dd963(tmp_path / "nope.toml")
