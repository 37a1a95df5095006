"""The parameter schema: validation errors name file, key and reason; ROS param file round trip."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest
import yaml

from vtvl_common.params import (
    ConfigError,
    describe,
    flatten,
    from_flat,
    load_config,
    load_params_file,
    params_yaml,
    spec,
)


@dataclass(frozen=True)
class Inner:
    mass_kg: float = spec(1.0, "kg", 0.0, 10.0, "mass", lo_open=True)
    count: int = spec(3, "-", 0, 10, "count")
    shape: str = spec("ogive", "", doc="shape", choices=("ogive", "conical"))
    bias: tuple = spec((0.0, 0.0, 0.0), "m/s^2", -1.0, 1.0, "bias")
    on: bool = spec(True, "", doc="switch")


@dataclass(frozen=True)
class Outer:
    inner: Inner = field(default_factory=Inner)
    rate_hz: float = spec(50.0, "Hz", 1.0, 1000.0, "rate")


def test_defaults_and_round_trip(tmp_path):
    cfg = Outer()
    flat = flatten(cfg)
    assert flat["inner.mass_kg"] == 1.0 and flat["inner.bias"] == [0.0, 0.0, 0.0]
    p = tmp_path / "p.yaml"
    p.write_text(params_yaml({"node": flat}))
    assert yaml.safe_load(p.read_text())["node"]["ros__parameters"]["inner"]["count"] == 3
    assert load_config(Outer, [p], "node") == cfg


@pytest.mark.parametrize(
    ("key", "value", "reason"),
    [
        ("inner.mass_kg", -1.0, "below the valid range"),
        ("inner.mass_kg", 0.0, "below the valid range"),  # open lower bound
        ("inner.mass_kg", 11, "above the valid range"),
        ("inner.mass_kg", "heavy", "must be a number"),
        ("inner.mass_kg", math.nan, "finite"),
        ("inner.count", 2.5, "integer"),
        ("inner.shape", "round", "must be one of"),
        ("inner.bias", [0.0, 0.0], "3 elements"),
        ("inner.bias", [0.0, 2.0, 0.0], "element 1"),
        ("inner.on", "yes", "true or false"),
        ("inner.mas_kg", 1.0, "unknown key (did you mean inner.mass_kg?)"),
    ],
)
def test_bad_values_name_file_key_reason(tmp_path, key, value, reason):
    p = tmp_path / "bad.yaml"
    p.write_text(params_yaml({"node": {key: value}}))
    with pytest.raises(ConfigError) as exc:
        load_config(Outer, [p], "node")
    assert exc.value.key == key
    assert str(p) in str(exc.value) and key in str(exc.value) and reason in str(exc.value)


def test_later_file_wins_and_error_names_the_file_holding_the_bad_key(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(params_yaml({"node": {"rate_hz": 100.0}}))
    b.write_text(params_yaml({"node": {"inner.count": 7}}))
    cfg = load_config(Outer, [a, b], "node")
    assert cfg.rate_hz == 100.0 and cfg.inner.count == 7
    b.write_text(params_yaml({"node": {"rate_hz": 0.5}}))
    with pytest.raises(ConfigError, match=r"b\.yaml: rate_hz"):
        load_config(Outer, [a, b], "node")


def test_malformed_and_missing_files(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_params_file(tmp_path / "nope.yaml", "node")
    p = tmp_path / "m.yaml"
    p.write_text("node:\n  ros__parameters:\n    rate_hz: [1, 2\n")
    with pytest.raises(ConfigError, match=r"malformed YAML at line \d+"):
        load_params_file(p, "node")
    p.write_text("node:\n  rate_hz: 3\n")
    with pytest.raises(ConfigError, match="ros__parameters"):
        load_params_file(p, "node")


def test_wildcard_section_applies_and_other_nodes_are_ignored(tmp_path):
    p = tmp_path / "w.yaml"
    p.write_text(params_yaml({"/**": {"rate_hz": 20.0}, "other": {"rate_hz": 999.0}}))
    assert load_config(Outer, [p], "node").rate_hz == 20.0


def test_describe_lists_every_leaf_with_unit():
    names = {k: ps.unit for k, _d, ps in describe(Outer)}
    assert names == {
        "inner.mass_kg": "kg",
        "inner.count": "-",
        "inner.shape": "",
        "inner.bias": "m/s^2",
        "inner.on": "",
        "rate_hz": "Hz",
    }


def test_cross_field_validation_is_a_config_error():
    from vtvl_common.vehicle.config import VehicleConfig

    with pytest.raises(ConfigError, match="whole multiple"):
        from_flat(VehicleConfig, {"integration.physics_dt_s": 0.0015}, source="x.yaml")
