"""Downward rangefinder: its geometry against an independent ray-plane intersection, its noise, its limits
(REP 117's ±inf), its plant wiring (grid, the moving centre of mass) and its seed stream."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from vtvl_common.quaternion import to_rotmat
from vtvl_common.ranging import BEAM_DOWN_B, slant_range
from vtvl_common.vehicle.config import RangefinderConfig, VehicleConfig
from vtvl_sim.plant import G0, Plant
from vtvl_sim.sensors import RangefinderModel

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"


def _q(axis, angle):
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * a])


def _ray_ground(p_n, q_nb, lever_b, beam_b):
    """Independent reference: march the ray p_s + s d_n and solve z(s) = 0 by bisection."""
    R = np.array(to_rotmat(np.asarray(q_nb, dtype=float)))
    ps = np.asarray(p_n) + R @ np.asarray(lever_b)
    d = R @ np.asarray(beam_b)
    lo, hi = 0.0, 1e3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if ps[2] + mid * d[2] > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.mark.parametrize(
    "q", [_q([1, 0, 0], 0.0), _q([1, 0, 0], 0.4), _q([0.3, -1, 0.2], 0.55), _q([0, 0, 1], 2.0), _q([1, 1, 0], 0.2)]
)
def test_slant_range_is_the_ray_ground_intersection(q):
    p = np.array([3.0, -2.0, 4.7])
    lever = np.array([0.02, 0.05, -0.17])
    rho, c = slant_range(p, q, lever, BEAM_DOWN_B)
    assert rho == pytest.approx(_ray_ground(p, q, lever, BEAM_DOWN_B), abs=1e-9)
    R = np.array(to_rotmat(q))
    assert c == pytest.approx(R[2, 2])  # the beam's cosine to the downward vertical = the body axis's tilt cosine


def test_beam_pointing_up_has_no_range():
    rho, c = slant_range(np.array([0.0, 0.0, 3.0]), _q([1, 0, 0], 2.0), np.zeros(3), BEAM_DOWN_B)
    assert c < 0.0 and rho == math.inf


def test_model_noise_is_white_with_the_configured_std_and_one_draw_per_sample():
    cfg = RangefinderConfig(noise_std_m=0.02)
    model = RangefinderModel(cfg, np.random.default_rng(3))
    ref = np.random.default_rng(3)
    p, q, cg = np.array([0.0, 0.0, 2.0]), _q([1, 0, 0], 0.3), 0.24
    truth = slant_range(p, q, model.lever_arm_b(cg), BEAM_DOWN_B)[0]
    n = 20000
    e = np.empty(n)
    for i in range(n):
        e[i] = model.sample(p, q, cg) - truth
        if i < 5:
            assert e[i] == pytest.approx(0.02 * ref.standard_normal(), abs=1e-12)
    s = float(np.sum(e**2) / 0.02**2)
    assert chi2.ppf(1e-6, n) < s < chi2.ppf(1 - 1e-6, n)
    assert abs(e.mean()) < 5 * 0.02 / math.sqrt(n)
    # an out-of-range reading still draws its normal: the stream after it is the same
    a = RangefinderModel(cfg, np.random.default_rng(9))
    b = RangefinderModel(cfg, np.random.default_rng(9))
    assert a.sample(np.array([0.0, 0.0, 50.0]), q, cg) == math.inf
    b.sample(p, q, cg)
    assert a.sample(p, q, cg) == b.sample(p, q, cg)


def test_limits_follow_rep_117():
    cfg = RangefinderConfig(noise_std_m=0.0, min_range_m=0.1, max_range_m=10.0, max_incidence_rad=0.5)
    m = RangefinderModel(cfg, np.random.default_rng(0))
    up = _q([1, 0, 0], 0.0)
    cg = cfg.mount_from_tail_m + 0.2  # the sensor 0.2 m below the CG
    assert m.sample(np.array([0.0, 0.0, 5.0]), up, cg) == pytest.approx(4.8)
    assert m.sample(np.array([0.0, 0.0, 10.3]), up, cg) == math.inf  # beyond max range: no return
    assert m.sample(np.array([0.0, 0.0, 0.25]), up, cg) == -math.inf  # closer than the minimum
    assert m.sample(np.array([0.0, 0.0, 5.0]), _q([0, 1, 0], 0.49), cg) < math.inf
    assert m.sample(np.array([0.0, 0.0, 5.0]), _q([0, 1, 0], 0.51), cg) == math.inf  # beyond the incidence limit


# ---------------------------------------------------------------------------- in the plant


def _vacuum(rf: RangefinderConfig, seed: int = 0) -> Plant:
    cfg = replace(VehicleConfig(aero_enabled=False), rangefinder=rf)
    cfg = replace(cfg, landing_motor=replace(cfg.landing_motor, enabled=False))
    return Plant(cfg, None, None, seed)


def test_plant_reading_is_the_tilted_drop_at_its_instant():
    """A tilted, non-rotating body falling in vacuum: p_z = z0 + v0 t - g t²/2, the beam's cosine fixed; every
    50 Hz instant read once, on the grid, equal to the ray-ground distance from the true CG (noise off)."""
    rf = RangefinderConfig(noise_std_m=0.0, max_range_m=200.0, max_incidence_rad=1.0)
    plant = _vacuum(rf)
    q = _q([1.0, 0.5, 0.0], 0.35)
    z0, vz0 = 9.0, 2.0
    plant.set_state([1.0, 2.0, z0], [0.5, -0.3, vz0], q_nb=q, airborne=True)
    outs = []
    while not plant.done and len(outs) < 150:
        outs.append(plant.step(np.zeros(3)))
    samples = [s for o in outs for s in o.range]
    t = np.array([s.t_s for s in samples])
    assert len(samples) > 50
    np.testing.assert_allclose(t * 50.0, np.round(t * 50.0), atol=1e-9)  # the 1/50 s grid
    assert len(set(np.round(t * 50.0).astype(int))) == len(samples)  # each instant once
    cg = outs[0].truth.cg_from_tail_m  # no motors: the CG does not move
    lever = RangefinderModel(rf, np.random.default_rng(0)).lever_arm_b(cg)
    for s in samples[::7]:
        dt = s.t_s
        p = np.array([1.0 + 0.5 * dt, 2.0 - 0.3 * dt, z0 + vz0 * dt - 0.5 * G0 * dt * dt])
        if s.range_m in (math.inf, -math.inf):
            continue
        assert s.range_m == pytest.approx(_ray_ground(p, q, lever, BEAM_DOWN_B), abs=1e-6)


def test_on_the_pad_the_reading_is_the_sensor_height_from_the_true_cg():
    """Upright on the pad the reading is the sensor's height: the CG height minus (CG - mount) from the tail."""
    base = VehicleConfig()
    cfg = replace(base, rangefinder=replace(base.rangefinder, noise_std_m=0.0))
    plant = Plant.from_config(cfg, CONFIG_DIR, 0)
    out = plant.step(np.zeros(3))
    tr = out.truth
    expect = tr.p_n[2] - (tr.cg_from_tail_m - cfg.rangefinder.mount_from_tail_m)
    assert out.range and all(s.range_m == pytest.approx(expect, abs=1e-9) for s in out.range)
    # the tail stands tip_below_tail above the ground: the sensor reads that plus its mount height
    assert expect == pytest.approx(cfg.legs.tip_below_tail_m + cfg.rangefinder.mount_from_tail_m, abs=2e-3)


def _flight(enabled: bool, seed: int):
    base = VehicleConfig()
    cfg = replace(base, rangefinder=replace(base.rangefinder, enabled=enabled))
    plant = Plant.from_config(cfg, CONFIG_DIR, seed)
    outs = []
    for _ in range(200):
        outs.append(plant.step(np.zeros(3)))
    return outs


def test_carrying_it_leaves_the_imu_and_baro_streams_byte_identical():
    off, on = _flight(False, 13), _flight(True, 13)
    assert all(o.range == [] for o in off) and sum(len(o.range) for o in on) == 200
    for a, b in zip(off, on, strict=True):
        assert [s.gyro_rad_s.tobytes() + s.accel_m_s2.tobytes() for s in a.imu] == [
            s.gyro_rad_s.tobytes() + s.accel_m_s2.tobytes() for s in b.imu
        ]
        assert [s.pressure_pa for s in a.baro] == [s.pressure_pa for s in b.baro]


def test_same_seed_same_readings_other_seed_other_readings():
    a = [s.range_m for o in _flight(True, 4) for s in o.range]
    b = [s.range_m for o in _flight(True, 4) for s in o.range]
    c = [s.range_m for o in _flight(True, 5) for s in o.range]
    assert a == b
    assert a != c
