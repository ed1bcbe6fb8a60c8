"""pylander.Config: constructors, dict/TOML/JSON round trips, validated section attributes (nested
ones too), the keys renamed since earlier versions."""

from __future__ import annotations

import copy
import json
import math
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import pylander

SECTIONS = [
    "moon", "vehicle", "orbit", "phase_a", "phase_b", "control", "pwm", "thrust_estimation",
    "delay_estimation", "dispersions", "envelope", "integrator", "navigation", "actuators",
    "mass_properties", "target",
]


def sections(d: dict[str, Any], path: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], dict[str, Any]]]:
    """Every section of a configuration dict, nested ones too, as (path, fields)."""
    out = []
    for key, value in d.items():
        if isinstance(value, dict):
            out.append((path + (key,), value))
            out += sections(value, path + (key,))
    return out


def section_of(cfg: pylander.Config, path: tuple[str, ...]) -> Any:
    obj: Any = cfg
    for key in path:
        obj = getattr(obj, key)
    return obj


def test_defaults_and_the_papers_rules() -> None:
    cfg = pylander.Config()
    assert cfg == pylander.Config.default()
    assert cfg.vehicle.mass == 1283.0
    assert cfg.vehicle.thrust == 4730.0
    assert cfg.moon.mu == 4.902800066e12
    assert cfg.phase_a.dt == 5.0 and cfg.phase_b.dt == 0.2
    assert cfg.phase_a.guidance == "flat"
    assert cfg.phase_b.surface_relative_eta is True
    assert isinstance(cfg.phase_a.flat.max_iterations, int)
    assert isinstance(cfg.phase_a.flat.tolerance, float)
    assert cfg.periselenium_speed() == pytest.approx(1692.338352097378, abs=1e-6)
    assert repr(cfg) == "Config()"
    # this project's four departures from the paper's rules, and the paper's rules without them
    assert (cfg.phase_b.pad_lever, cfg.phase_b.v_r_guard, cfg.phase_b.terminal_jet_horizon) == (1.0, 0.005, 0.4)
    assert cfg.control.freeze_adaptation_when_saturated is True
    paper = pylander.Config.paper_rules()
    assert (paper.phase_b.pad_lever, paper.phase_b.v_r_guard, paper.phase_b.terminal_jet_horizon) == (0, 0, 0)
    assert paper.control.freeze_adaptation_when_saturated is False
    assert repr(paper) == "Config.paper_rules()"
    assert paper != cfg
    assert paper.to_dict()["vehicle"] == cfg.to_dict()["vehicle"]
    assert not hasattr(pylander.Config, "paper")


def test_to_dict_has_every_section_and_the_sections_expose_every_field() -> None:
    cfg = pylander.Config()
    d = cfg.to_dict()
    # The sections, and the fields of each, come in declaration order: that of to_json, to_toml
    # and the CLI's configuration files (not sorted).
    assert list(d) == SECTIONS
    as_json = json.loads(cfg.to_json())
    assert list(as_json) == SECTIONS
    tables = [line for line in cfg.to_toml().splitlines() if line.startswith("[")]
    assert [t for t in tables if "." not in t] == [f"[{n}]" for n in SECTIONS]
    assert "[phase_a.flat]" in tables
    found = sections(d)
    assert ("phase_a", "flat") in [p for p, _ in found]
    for path, fields in found:
        section = section_of(cfg, path)
        assert isinstance(section, pylander.Section)
        cls = type(section)
        assert cls.__name__ == "".join(p.title().replace("_", "") for p in path) + "Section"
        assert getattr(pylander, cls.__name__) is cls
        assert list(section.to_dict()) == list(fields), path
        props = {k for k, v in vars(cls).items() if not k.startswith("_")}
        assert props == set(fields), path
        assert set(fields) <= set(dir(section))
        assert section.to_dict() == fields
        for field, value in fields.items():
            if isinstance(value, dict):
                assert isinstance(getattr(section, field), pylander.Section)
            else:
                assert getattr(section, field) == value
                assert type(getattr(section, field)) is type(value)
        assert repr(section).startswith(cls.__name__ + "(")
        assert cls(cfg).to_dict() == fields  # a section class is a view of its section
    assert repr(cfg.phase_a) == (
        "PhaseASection(hover_altitude=50.0, dt=5.0, guidance='flat', flat=PhaseAFlatSection(theta0_guess_deg=180.0, "
        "thetaf_guess_deg=120.0, tolerance=1e-09, max_iterations=50), optimal=PhaseAOptimalSection(steps=32, "
        "warm_steps=16, tolerance=1e-06, max_iterations=30, terminal_tilt_deg=35.0, terminal_tilt_rate_deg_s=10.0, "
        "terminal_tilt_accel_deg_s2=5.0))"
    )
    with pytest.raises(TypeError, match="base"):
        pylander.Section(cfg)


def test_unknown_and_renamed_attributes() -> None:
    cfg = pylander.Config()
    with pytest.raises(AttributeError):
        cfg.no_such_section  # type: ignore[attr-defined]  # noqa: B018
    with pytest.raises(AttributeError, match="no_such_field"):
        cfg.vehicle.no_such_field  # type: ignore[attr-defined]  # noqa: B018
    with pytest.raises(AttributeError, match=r"phase_a\.tolerance was renamed: use phase_a\.flat\.tolerance"):
        cfg.phase_a.tolerance  # type: ignore[attr-defined]  # noqa: B018
    with pytest.raises(AttributeError):
        cfg.phase_a.tolerance = 1e-9  # type: ignore[attr-defined]
    with pytest.raises(AttributeError):
        cfg.phase_a.flat = cfg.phase_a.flat  # type: ignore[misc]
    with pytest.raises(AttributeError):
        cfg.vehicle = cfg.vehicle  # type: ignore[misc]
    for old, new in [("tolerance", "tolerance"), ("max_iterations", "max_iterations"),
                     ("theta0_guess_deg", "theta0_guess_deg"), ("thetaf_guess_deg", "thetaf_guess_deg")]:
        with pytest.raises(ValueError, match=rf"phase_a\.{old} was renamed: use phase_a\.flat\.{new}"):
            pylander.Config.from_dict({"phase_a": {old: 1}})
        with pytest.raises(ValueError, match=rf"phase_a\.{old} was renamed: use phase_a\.flat\.{new}"):
            pylander.Config.from_toml_string(f"[phase_a]\n{old} = 1\n")


def test_nested_sections() -> None:
    cfg = pylander.Config.from_dict({"phase_a": {"dt": 2.5, "flat": {"tolerance": 1e-10, "max_iterations": 80}}})
    assert cfg.phase_a.dt == 2.5
    assert cfg.phase_a.flat.tolerance == 1e-10 and cfg.phase_a.flat.max_iterations == 80
    assert cfg.phase_a.flat.theta0_guess_deg == pylander.Config().phase_a.flat.theta0_guess_deg
    assert cfg.to_dict()["phase_a"]["flat"]["tolerance"] == 1e-10
    assert "phase_a.flat.tolerance=1e-10" in repr(cfg) and "phase_a.flat.max_iterations=80" in repr(cfg)
    flat = cfg.phase_a.flat
    flat.tolerance = 1e-8
    assert cfg.phase_a.flat.tolerance == 1e-8
    with pytest.raises(ValueError, match=r"phase_a\.flat\.tolerance"):
        flat.tolerance = -1.0
    with pytest.raises(ValueError, match=r"phase_a\.flat\.max_iterations"):
        flat.max_iterations = 0
    with pytest.raises(ValueError, match=r"phase_a\.flat\.nope"):
        pylander.Config.from_dict({"phase_a": {"flat": {"nope": 1.0}}})
    with pytest.raises(TypeError, match=r"phase_a\.flat"):
        pylander.Config.from_dict({"phase_a": {"flat": 1.0}})
    with pytest.raises(TypeError, match=r"phase_a\.flat"):
        pylander.Config().update({"phase_a": {"flat": 1.0}})


def test_enum_fields() -> None:
    cfg = pylander.Config()
    cfg.phase_a.guidance = "flat"
    assert cfg.phase_a.guidance == "flat"
    with pytest.raises(ValueError, match=r"phase_a\.guidance.*newton"):
        cfg.phase_a.guidance = "newton"  # type: ignore[assignment]
    with pytest.raises(TypeError, match=r"phase_a\.guidance"):
        cfg.phase_a.guidance = 1  # type: ignore[assignment]
    with pytest.raises(ValueError, match=r"phase_a\.guidance"):
        pylander.Config.from_dict({"phase_a": {"guidance": "newton"}})
    assert cfg == pylander.Config()


def test_from_dict_is_partial_and_round_trips() -> None:
    cfg = pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}, "integrator": {"max_step": 0.02}})
    assert cfg.vehicle.thrust == 5000.0
    assert cfg.integrator.max_step == 0.02
    assert cfg.vehicle.mass == 1283.0
    assert cfg.moon.to_dict() == pylander.Config().moon.to_dict()
    assert pylander.Config.from_dict(cfg.to_dict()) == cfg
    assert pylander.Config.from_dict({}) == pylander.Config()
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
    with pytest.raises(TypeError, match=r"phase_a\.flat\.max_iterations"):
        pylander.Config.from_dict({"phase_a": {"flat": {"max_iterations": 10.5}}})
    with pytest.raises(TypeError, match=r"phase_a\.flat\.max_iterations"):
        pylander.Config.from_dict({"phase_a": {"flat": {"max_iterations": True}}})
    with pytest.raises(TypeError, match=r"vehicle\.thrust"):
        pylander.Config.from_dict({"vehicle": {"thrust": True}})
    with pytest.raises(TypeError, match=r"phase_b\.surface_relative_eta"):
        pylander.Config.from_dict({"phase_b": {"surface_relative_eta": 1}})
    with pytest.raises(TypeError):
        pylander.Config.from_dict({"vehicle": 5})
    with pytest.raises(TypeError):
        pylander.Config.from_dict([("vehicle", {})])  # type: ignore[arg-type]


def test_fields_are_settable_and_validated() -> None:
    cfg = pylander.Config()
    cfg.vehicle.thrust = 5000.0
    assert cfg.vehicle.thrust == 5000.0
    assert cfg.to_dict()["vehicle"]["thrust"] == 5000.0
    vehicle = cfg.vehicle
    vehicle.mass = 1300
    assert cfg.vehicle.mass == 1300.0
    cfg.phase_a.flat.max_iterations = 80
    cfg.phase_b.surface_relative_eta = False
    assert cfg.phase_a.flat.max_iterations == 80 and cfg.phase_b.surface_relative_eta is False
    cfg.vehicle.thrust = np.float64(5001.0)  # anything with __float__ for a float
    assert cfg.vehicle.thrust == 5001.0 and type(cfg.vehicle.thrust) is float
    cfg.phase_a.flat.max_iterations = np.int64(81)  # anything with __index__ for an int
    assert cfg.phase_a.flat.max_iterations == 81
    before = cfg.to_dict()
    for section, field, value in [
        ("vehicle", "mass", -1.0),
        ("vehicle", "mass", 0.0),
        ("vehicle", "thrust", math.nan),
        ("vehicle", "thrust", 1500.0),  # too weak to hover
        ("phase_b", "dt", 0.25),
        ("integrator", "max_step", 0.0),
        ("dispersions", "r0_sigma", -1.0),
        ("phase_b", "pad_lever", math.inf),
        ("phase_b", "rate_gate_deg_s", math.nan),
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
    with pytest.raises(TypeError, match=r"phase_b\.surface_relative_eta"):
        cfg.phase_b.surface_relative_eta = 1  # type: ignore[assignment]
    with pytest.raises(TypeError, match=r"phase_a\.flat\.max_iterations"):
        cfg.phase_a.flat.max_iterations = 10.0  # type: ignore[assignment]
    for bad in (2**40, -1, 2**70):
        with pytest.raises(ValueError, match=r"phase_a\.flat\.max_iterations"):
            cfg.phase_a.flat.max_iterations = bad
    assert cfg.to_dict() == before


def test_update_is_atomic() -> None:
    cfg = pylander.Config()
    cfg.update({"phase_a": {"flat": {"tolerance": 1e-10}}})
    assert cfg.phase_a.flat.tolerance == 1e-10
    # dry_mass above the current mass is only valid together with the new mass
    cfg.update({"vehicle": {"mass": 2000.0, "dry_mass": 1100.0, "thrust": 9000.0}})
    assert (cfg.vehicle.mass, cfg.vehicle.dry_mass) == (2000.0, 1100.0)
    before = cfg.to_dict()
    with pytest.raises(ValueError, match=r"vehicle\.dry_mass"):
        cfg.update({"vehicle": {"dry_mass": 3000.0}, "moon": {"j2": 0.0}})
    with pytest.raises(ValueError, match=r"phase_a\.tolerance was renamed"):
        cfg.update({"moon": {"j2": 0.0}, "phase_a": {"tolerance": 1e-9}})
    with pytest.raises(ValueError, match=r"phase_a\.flat\.max_iterations"):
        cfg.update({"moon": {"j2": 0.0}, "phase_a": {"flat": {"max_iterations": 2**40}}})
    assert cfg.to_dict() == before


def test_toml_round_trip(tmp_path: Path) -> None:
    cfg = pylander.Config.from_dict({
        "vehicle": {"thrust": 5000.0}, "phase_b": {"rate_gate_deg_s": -1.0}, "phase_a": {"flat": {"tolerance": 1e-10}},
    })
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
    assert cfg != pylander.Config()
    paper = pylander.Config.paper_rules()
    assert pickle.loads(pickle.dumps(paper)) == paper


@pytest.mark.parametrize("field", ["site_downrange_km", "ignition_margin_km", "site_horizon_s"])
@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_an_unset_optional_number_given_a_non_finite_value_names_its_bound(field: str, value: float) -> None:
    """The optional ``[target]`` numbers are absent by default: a NaN or an infinity for one, in
    a dict or set on the section, is the configuration error naming the key and its bound, not
    a JSON or type error."""
    with pytest.raises(ValueError, match=rf"target\.{field} = (NaN|-?inf): must be finite"):
        pylander.Config.from_dict({"target": {field: value}})
    cfg = pylander.Config()
    with pytest.raises(ValueError, match=rf"target\.{field} = (NaN|-?inf): must be finite"):
        setattr(cfg.target, field, value)
    assert cfg == pylander.Config()
    assert pylander.Config.from_dict({"target": {"site_downrange_km": 395}}).target.site_downrange_km == 395.0
