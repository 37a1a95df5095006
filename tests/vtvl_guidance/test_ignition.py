"""Optimal ignition time (§5.1): the vectorised burn against scipy, the γ table against direct optimisation, the
cache."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from vtvl_guidance.config import IgnitionSection
from vtvl_guidance.ignition import IgnitionTable
from vtvl_guidance.model import GuidanceModel

from vtvl_common.vehicle.config import VehicleConfig

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"
SMALL = IgnitionSection(height_max_m=60.0, speed_max_m_s=30.0, height_points=13, speed_points=11)


@pytest.fixture(scope="module")
def model() -> GuidanceModel:
    v = VehicleConfig()
    v = replace(v, airframe=replace(v.airframe, dry_mass_kg=0.92))
    return GuidanceModel.from_config(v, CONFIG_DIR)


def test_vectorised_burn_matches_scipy(model):
    """The fixed-step RK4 over many states equals scipy's adaptive integrator (rtol 1e-9) on the same model."""
    states = [(25.0, 15.0), (15.0, 12.0), (30.0, 17.0), (40.0, 5.0)]
    fast = IgnitionTable.touchdown_speeds(model, [h for h, _ in states], [v for _, v in states])
    for (h, v), s in zip(states, fast):
        ref = IgnitionTable.touchdown_speed_ode(model, h, v)
        assert s == pytest.approx(ref, rel=3e-4)


def test_contact_before_burnout_is_a_failure(model):
    """Ignited too low and fast, the feet meet the ground while the motor burns: inf (the paper's fail)."""
    assert math.isinf(IgnitionTable.touchdown_speeds(model, [5.0], [20.0])[0])
    assert math.isinf(IgnitionTable.touchdown_speed_ode(model, 5.0, 20.0))


def test_vacuum_free_fall_after_burnout_is_energy():
    """In vacuum the fall after burnout is free: a burn that ends at rest at height h touches down at sqrt(2 g h),
    checked on a state integrated forward by the model's own burn."""
    v = VehicleConfig(aero_enabled=False)
    v = replace(v, airframe=replace(v.airframe, dry_mass_kg=0.92))
    m = GuidanceModel.from_config(v, CONFIG_DIR)
    h_bo, v_bo, touched = IgnitionTable._integrate(m, np.array([40.0]), np.array([-10.0]))
    assert not touched[0] and v_bo[0] > 0.0  # this one ends climbing
    expect = math.sqrt(v_bo[0] ** 2 + 2.0 * 9.80665 * h_bo[0])
    assert IgnitionTable._fall_speed(m, h_bo, v_bo)[0] == pytest.approx(expect, rel=2e-3)


def test_gamma_table_against_direct_optimisation(model):
    """The linear γ interpolant is within 10 ms of the directly optimised coast time, and better than the paper's
    nearest neighbour. The optimum sits at the edge of the cliff (a hair later, the feet touch before burnout:
    1 ms of timing moves the stop by ~4 cm), so a fire 5 ms ahead of the table's γ must still land, slowly."""
    tab = IgnitionTable.build(model, SMALL)
    pts = np.array([[30.0, 5.0], [25.0, 12.0], [40.0, 2.0], [50.0, 8.0]])
    err = tab.interpolation_error(model, pts)
    assert err["linear"]["gamma_max_s"] < 0.01
    assert err["linear"]["gamma_rms_s"] <= err["nearest"]["gamma_rms_s"]
    h0, v0 = 40.0, 2.0
    g = tab.gamma(h0, v0) - 0.005
    _t, H, V = IgnitionTable.coast_paths(model, np.array([h0]), np.array([v0]), g, dt=0.001)
    s_early = IgnitionTable.touchdown_speeds(model, [H[-1, 0]], [V[-1, 0]])[0]
    assert math.isfinite(s_early) and s_early < 3.0


def test_table_is_cached_by_vehicle(model, tmp_path, monkeypatch):
    monkeypatch.setenv("VTVL_CACHE_DIR", str(tmp_path))
    a = IgnitionTable.cached(model, SMALL)
    files = list((tmp_path / "guidance").glob("ignition-*.npz"))
    assert len(files) == 1
    b = IgnitionTable.cached(model, SMALL)
    np.testing.assert_array_equal(a.gamma_s, b.gamma_s)
    assert b.generation_s == a.generation_s  # loaded, not rebuilt
    heavier = GuidanceModel.from_config(
        replace(model.vehicle, airframe=replace(model.vehicle.airframe, dry_mass_kg=0.95)), CONFIG_DIR
    )
    IgnitionTable.cached(heavier, SMALL)
    assert len(list((tmp_path / "guidance").glob("ignition-*.npz"))) == 2
    files[0].write_bytes(b"not a table")  # a damaged cache file is rebuilt, not trusted
    c = IgnitionTable.cached(model, SMALL)
    np.testing.assert_allclose(c.gamma_s, a.gamma_s)
