"""pylander.Config: constructors, dict/TOML/JSON round trips, validated section attributes."""

from __future__ import annotations

import copy
import json
import math
import pickle
from pathlib import Path

import pytest

import pylander

SECTIONS = [
    "moon", "vehicle", "orbit", "phase_a", "phase_b", "control", "pwm", "dispersions", "envelope", "integrator",
]


def test_paper_defaults() -> None:
    cfg = pylander.Config.paper()
    assert cfg == pylander.Config()
    assert cfg.vehicle.mass == 1283.0
    assert cfg.vehicle.thrust == 4730.0
    assert cfg.moon.mu == 4.902800066e12
    assert cfg.phase_a.dt == 5.0 and cfg.phase_b.dt == 0.2
    assert cfg.phase_b.surface_relative_eta is True
    assert isinstance(cfg.phase_a.max_iterations, int)
    assert cfg.periselenium_speed() == pytest.approx(1692.338352097378, abs=1e-6)
    assert repr(cfg) == "Config.paper()"


def test_to_dict_has_every_section_and_the_sections_expose_every_field() -> None:
    cfg = pylander.Config.paper()
    d = cfg.to_dict()
    # The sections, and the fields of each, come in declaration order: that of to_json, to_toml
    # and the CLI's configuration files (not sorted).
    assert list(d) == SECTIONS
    as_json = json.loads(cfg.to_json())
    assert list(as_json) == SECTIONS
    assert [line for line in cfg.to_toml().splitlines() if line.startswith("[")] == [f"[{n}]" for n in SECTIONS]
    for name in SECTIONS:
        assert list(d[name]) == list(as_json[name]), name
        assert list(getattr(cfg, name).to_dict()) == list(as_json[name]), name
        section = getattr(cfg, name)
        props = {k for k, v in vars(type(section)).items() if not k.startswith("_") and k != "to_dict"}
        assert props == set(d[name]), name
        assert section.to_dict() == d[name]
        for field, value in d[name].items():
            assert getattr(section, field) == value
        assert type(section).__name__ in repr(section)


def test_from_dict_is_partial_and_round_trips() -> None:
    cfg = pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}, "integrator": {"max_step": 0.02}})
    assert cfg.vehicle.thrust == 5000.0
    assert cfg.integrator.max_step == 0.02
    assert cfg.vehicle.mass == 1283.0
    assert cfg.moon.to_dict() == pylander.Config.paper().moon.to_dict()
    assert pylander.Config.from_dict(cfg.to_dict()) == cfg
    assert pylander.Config.from_dict({}) == pylander.Config.paper()
    assert "vehicle.thrust=5000" in repr(cfg)
    # ints are accepted for floats
    assert pylander.Config.from_dict({"vehicle": {"thrust": 5000}}).vehicle.thrust == 5000.0


def test_from_dict_rejects_unknown_keys_and_bad_values() -> None:
    with pytest.raises(ValueError, match=r"vehicle\.thrust_n"):
        pylander.Config.from_dict({"vehicle": {"thrust_n": 5000.0}})
    with pytest.raises(ValueError, match="vehicel"):
        pylander.Config.from_dict({"vehicel": {}})
    with pytest.raises(ValueError, match=r"vehicle\.mass"):
        pylander.Config.from_dict({"vehicle": {"mass": -1.0}})
    with pytest.raises(ValueError, match=r"vehicle\.thrust.*finite"):
        pylander.Config.from_dict({"vehicle": {"thrust": math.nan}})
    with pytest.raises(TypeError, match=r"vehicle\.mass"):
        pylander.Config.from_dict({"vehicle": {"mass": "heavy"}})
    with pytest.raises(TypeError, match=r"phase_a\.max_iterations"):
        pylander.Config.from_dict({"phase_a": {"max_iterations": 10.5}})
    with pytest.raises(TypeError, match=r"phase_b\.surface_relative_eta"):
        pylander.Config.from_dict({"phase_b": {"surface_relative_eta": 1}})
    with pytest.raises(TypeError):
        pylander.Config.from_dict({"vehicle": 5})
    with pytest.raises(TypeError):
        pylander.Config.from_dict([("vehicle", {})])  # type: ignore[arg-type]


def test_fields_are_settable_and_validated() -> None:
    cfg = pylander.Config.paper()
    cfg.vehicle.thrust = 5000.0
    assert cfg.vehicle.thrust == 5000.0
    assert cfg.to_dict()["vehicle"]["thrust"] == 5000.0
    vehicle = cfg.vehicle
    vehicle.mass = 1300
    assert cfg.vehicle.mass == 1300.0
    cfg.phase_a.max_iterations = 80
    cfg.phase_b.surface_relative_eta = False
    assert cfg.phase_a.max_iterations == 80 and cfg.phase_b.surface_relative_eta is False
    before = cfg.to_dict()
    for section, field, value in [
        ("vehicle", "mass", -1.0),
        ("vehicle", "mass", 0.0),
        ("vehicle", "thrust", math.nan),
        ("vehicle", "thrust", 1500.0),  # too weak to hover
        ("phase_b", "dt", 0.25),
        ("integrator", "max_step", 0.0),
        ("dispersions", "r0_sigma", -1.0),
    ]:
        with pytest.raises(ValueError, match=rf"{section}\.{field}"):
            setattr(getattr(cfg, section), field, value)
    assert cfg.to_dict() == before, "a rejected value must leave the configuration unchanged"
    with pytest.raises(TypeError, match=r"vehicle\.mass"):
        cfg.vehicle.mass = "heavy"  # type: ignore[assignment]
    with pytest.raises(AttributeError):
        cfg.vehicle.no_such_field = 1.0  # type: ignore[attr-defined]
    with pytest.raises((AttributeError, TypeError)):
        del cfg.vehicle.mass
    with pytest.raises(ValueError, match="max_iterations"):
        cfg.phase_a.max_iterations = 2**40


def test_update_is_atomic() -> None:
    cfg = pylander.Config.paper()
    # dry_mass above the current mass is only valid together with the new mass
    cfg.update({"vehicle": {"mass": 2000.0, "dry_mass": 1500.0, "thrust": 9000.0}})
    assert (cfg.vehicle.mass, cfg.vehicle.dry_mass) == (2000.0, 1500.0)
    before = cfg.to_dict()
    with pytest.raises(ValueError, match=r"vehicle\.dry_mass"):
        cfg.update({"vehicle": {"dry_mass": 3000.0}, "moon": {"j2": 0.0}})
    assert cfg.to_dict() == before


def test_toml_round_trip(tmp_path: Path) -> None:
    cfg = pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}, "phase_b": {"rate_gate_deg_s": -1.0}})
    path = tmp_path / "cfg.toml"
    path.write_text(cfg.to_toml())
    assert pylander.Config.from_toml(path) == cfg
    assert pylander.Config.from_toml(str(path)) == cfg
    assert pylander.Config.from_toml_string(cfg.to_toml()) == cfg
    partial = tmp_path / "partial.toml"
    partial.write_text("[vehicle]\nthrust = 5000.0\n")
    assert pylander.Config.from_toml(partial).vehicle.thrust == 5000.0
    partial.write_text("[vehicle]\nthrust_n = 5000.0\n")
    with pytest.raises(ValueError, match="thrust_n"):
        pylander.Config.from_toml(partial)
    partial.write_text("[vehicle]\nmass = -3.0\n")
    with pytest.raises(ValueError, match=r"vehicle\.mass"):
        pylander.Config.from_toml(partial)
    with pytest.raises(OSError):
        pylander.Config.from_toml(tmp_path / "missing.toml")
    with pytest.raises(ValueError):
        pylander.Config.from_toml_string("not = [valid")


def test_json_pickle_and_copies() -> None:
    cfg = pylander.Config.from_dict({"vehicle": {"thrust": 5000.1234567890123}})
    assert pylander.Config.from_json(cfg.to_json()) == cfg
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    for other in (cfg.copy(), copy.copy(cfg), copy.deepcopy(cfg)):
        assert other == cfg
        other.vehicle.thrust = 6000.0
        assert cfg.vehicle.thrust == 5000.1234567890123
    with pytest.raises(ValueError):
        pylander.Config.from_json('{"vehicle": {"mass": -1.0}}')
    with pytest.raises(ValueError):
        pylander.Config.from_json("{")
    assert cfg != pylander.Config.paper()
