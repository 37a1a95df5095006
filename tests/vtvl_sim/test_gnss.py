"""GNSS receiver model and its plant wiring: noise statistics, measurement grid, latency delivery, seeds."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from vtvl_common.vehicle.config import GnssConfig, VehicleConfig
from vtvl_sim.plant import G0, Plant
from vtvl_sim.sensors import GnssModel

CONFIG_DIR = Path(__file__).resolve().parents[2] / "src" / "vtvl_bringup" / "config"
ALPHA = 1e-6  # two-sided false-alarm probability of each statistical bound


def _chi2_bounds(n: int) -> tuple[float, float]:
    """Bounds of sum(e^2)/sigma^2 for n independent N(0, sigma^2) draws (known mean)."""
    return chi2.ppf(ALPHA / 2, n), chi2.ppf(1 - ALPHA / 2, n)


def _check_white(resid: np.ndarray, std: np.ndarray) -> None:
    """Per-axis variance inside chi^2 bounds, mean zero within 5 sigma/sqrt(n), axes uncorrelated."""
    n = resid.shape[0]
    lo, hi = _chi2_bounds(n)
    for j in range(resid.shape[1]):
        s = float(np.sum(resid[:, j] ** 2) / std[j] ** 2)
        assert lo < s < hi, (j, s, lo, hi)
        assert abs(resid[:, j].mean()) < 5.0 * std[j] / math.sqrt(n)
    c = np.corrcoef(resid.T)
    off = c[~np.eye(resid.shape[1], dtype=bool)]
    assert np.max(np.abs(off)) < 5.0 / math.sqrt(n)


# ---------------------------------------------------------------------------- the model alone


def test_model_noise_statistics_and_draw_order():
    cfg = GnssConfig(enabled=True, horizontal_std_m=1.5, vertical_std_m=3.0, velocity_std_m_s=0.1)
    model = GnssModel(cfg, np.random.default_rng(7))
    ref = np.random.default_rng(7)  # the same stream, read independently
    p = np.array([12.0, -40.0, 95.0])
    v = np.array([1.0, 2.0, -30.0])
    n = 20000
    res = np.empty((n, 6))
    for i in range(n):
        pm, vm = model.sample(p, v)
        res[i, :3] = pm - p
        res[i, 3:] = vm - v
        if i < 5:  # fixed order per fix: 3 position (e, n, u) then 3 velocity (e, n, u)
            xi = ref.standard_normal(6)
            np.testing.assert_allclose(res[i], xi * [1.5, 1.5, 3.0, 0.1, 0.1, 0.1], rtol=1e-12, atol=1e-12)
    _check_white(res, np.array([1.5, 1.5, 3.0, 0.1, 0.1, 0.1]))
    np.testing.assert_allclose(np.diag(model.position_cov_n), [2.25, 2.25, 9.0])
    np.testing.assert_allclose(np.diag(model.velocity_cov_n), [0.01, 0.01, 0.01])


def test_model_zero_noise_returns_truth_and_grid():
    cfg = GnssConfig(enabled=True, rate_hz=8.0, latency_s=0.25, horizontal_std_m=0.0, vertical_std_m=0.0,
                     velocity_std_m_s=0.0)  # fmt: skip
    model = GnssModel(cfg, np.random.default_rng(0))
    pm, vm = model.sample([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(pm, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(vm, [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(model.measurement_times(0.1, 0.6), [0.125, 0.25, 0.375, 0.5])
    assert model.publish_time(0.5) == 0.75


# ---------------------------------------------------------------------------- seed streams


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**31 - 1])
def test_spawn_four_keeps_the_first_three_children(seed):
    four = np.random.SeedSequence(seed).spawn(4)
    three = np.random.SeedSequence(seed).spawn(3)
    for a, b in zip(four[:3], three, strict=True):
        assert a.spawn_key == b.spawn_key
        np.testing.assert_array_equal(a.generate_state(8), b.generate_state(8))
        np.testing.assert_array_equal(
            np.random.default_rng(a).standard_normal(16), np.random.default_rng(b).standard_normal(16)
        )
    assert not np.array_equal(four[3].generate_state(8), four[2].generate_state(8))


# ---------------------------------------------------------------------------- in the plant


def _ballistic_plant(gnss: GnssConfig, seed: int, p0, v0) -> Plant:
    """Vacuum, no motors: the truth is the analytic parabola p0 + v0 t - g t^2 / 2 (RK4 is exact on it)."""
    cfg = replace(VehicleConfig(aero_enabled=False), gnss=gnss)
    cfg = replace(cfg, landing_motor=replace(cfg.landing_motor, enabled=False))
    plant = Plant(cfg, None, None, seed)
    plant.set_state(p0, v0, airborne=True)
    return plant


def _parabola(t, p0, v0):
    t = np.asarray(t)[:, None]
    return np.asarray(p0) + np.asarray(v0) * t + np.array([0.0, 0.0, -0.5 * G0]) * t**2, np.asarray(v0) + np.array(
        [0.0, 0.0, -G0]
    ) * t


def _fly(plant: Plant):
    outs = [plant.step(np.zeros(3))]
    while not plant.done:
        outs.append(plant.step(np.zeros(3)))
    return outs


P0, V0 = [5.0, -3.0, 1500.0], [4.0, -2.5, 30.0]


def test_fix_is_the_truth_at_its_measurement_instant():
    # 37 Hz is off the IMU/tick grid: the instants must be integration breakpoints, or v * dt errors appear
    gnss = GnssConfig(enabled=True, rate_hz=37.0, latency_s=0.0, horizontal_std_m=0.0, vertical_std_m=0.0,
                      velocity_std_m_s=0.0)  # fmt: skip
    outs = _fly(_ballistic_plant(gnss, 0, P0, V0))
    fixes = [f for o in outs for f in o.gnss]
    assert len(fixes) > 500
    t = np.array([f.t_s for f in fixes])
    p_ref, v_ref = _parabola(t, P0, V0)
    np.testing.assert_allclose(np.array([f.p_n for f in fixes]), p_ref, atol=1e-7)
    np.testing.assert_allclose(np.array([f.v_n for f in fixes]), v_ref, atol=1e-8)


def test_plant_fix_noise_matches_config_and_is_unbiased():
    gnss = GnssConfig(enabled=True, rate_hz=37.0, latency_s=0.05, horizontal_std_m=1.5, vertical_std_m=3.0,
                      velocity_std_m_s=0.1)  # fmt: skip
    res = []
    for seed in range(3):
        for o in _fly(_ballistic_plant(gnss, seed, P0, V0)):
            for f in o.gnss:
                p_ref, v_ref = _parabola([f.t_s], P0, V0)
                res.append(np.r_[f.p_n - p_ref[0], f.v_n - v_ref[0]])
    res = np.array(res)
    assert res.shape[0] > 2000
    _check_white(res, np.array([1.5, 1.5, 3.0, 0.1, 0.1, 0.1]))


@pytest.mark.parametrize(("rate_hz", "latency_s"), [(10.0, 0.1), (10.0, 0.0), (37.0, 0.037), (25.0, 0.53)])
def test_grid_latency_delivery_none_lost_or_duplicated(rate_hz, latency_s):
    gnss = GnssConfig(enabled=True, rate_hz=rate_hz, latency_s=latency_s)
    plant = _ballistic_plant(gnss, 3, [0.0, 0.0, 60.0], [0.0, 0.0, 15.0])
    outs = _fly(plant)
    tick = plant.tick_s
    td = [e for o in outs for e in o.events if e.name == "touchdown"]
    assert len(td) == 1
    t_td = td[0].t_s
    delivered = []
    for k, o in enumerate(outs):
        t0, t1 = k * tick, (k + 1) * tick
        assert o.t_s == pytest.approx(t1, abs=1e-12)
        for f in o.gnss:
            j = round(f.t_s * rate_hz)
            assert f.t_s == j / rate_hz  # exactly on the grid k / rate
            assert f.publish_t_s == pytest.approx(f.t_s + latency_s, abs=1e-12)
            # delivered in the tick whose window (t_k, t_k+1] holds the publication instant
            assert t0 + 1e-9 < f.publish_t_s <= t1 + 1e-9
            k_pub = math.ceil(f.publish_t_s / tick - 1e-6) - 1
            assert k_pub == k
            assert f.t_s < t_td  # nothing measured after touchdown
            delivered.append(j)
    pending = [round(f.t_s * rate_hz) for f in plant.gnss_undelivered]
    for f in plant.gnss_undelivered:
        assert f.publish_t_s > outs[-1].t_s + 1e-9  # left over only because the flight ended first
    # every grid instant before touchdown measured exactly once, in order
    expected = list(range(1, math.ceil(t_td * rate_hz - 1e-9)))
    assert delivered + pending == expected
    assert len(delivered) > 0


def _default_flight(gnss_enabled: bool, seed: int, rate_hz: float = 10.0, turbulence: float = 0.0):
    base = VehicleConfig()
    cfg = replace(
        base,
        gnss=replace(base.gnss, enabled=gnss_enabled, rate_hz=rate_hz),
        wind=replace(base.wind, speed_m_s=0.0, turbulence_intensity_m_s=turbulence),
    )
    plant = Plant.from_config(cfg, CONFIG_DIR, seed)
    return _fly(plant)


def _sensor_bytes(outs) -> bytes:
    parts = []
    for o in outs:
        for s in o.imu:
            parts += [np.float64(s.t_s).tobytes(), s.gyro_rad_s.tobytes(), s.accel_m_s2.tobytes()]
        for s in o.baro:
            parts += [np.float64(s.t_s).tobytes(), np.float64(s.pressure_pa).tobytes()]
    return b"".join(parts)


def test_disabled_is_empty_and_leaves_imu_baro_streams_byte_identical():
    off = _default_flight(False, 11, turbulence=0.2)
    on = _default_flight(True, 11, turbulence=0.2)
    assert all(o.gnss == [] for o in off)
    assert sum(len(o.gnss) for o in on) > 50
    # the default 10 Hz grid adds no new breakpoint (its instants are tick ends): byte-identical samples
    assert _sensor_bytes(on) == _sensor_bytes(off)
    assert len(on) == len(off)


def test_off_grid_rate_keeps_the_noise_streams():
    # 37 Hz adds breakpoints, which changes the RK4 sub-steps (round-off/truncation only), not the draws
    off = _default_flight(False, 5)
    on = _default_flight(True, 5, rate_hz=37.0)
    g_off = np.array([s.gyro_rad_s for o in off for s in o.imu])
    g_on = np.array([s.gyro_rad_s for o in on for s in o.imu])
    a_off = np.array([s.accel_m_s2 for o in off for s in o.imu])
    a_on = np.array([s.accel_m_s2 for o in on for s in o.imu])
    n = min(len(g_off), len(g_on))
    assert abs(len(g_off) - len(g_on)) <= 1
    # a different noise stream would differ by ~sigma (3e-3 rad/s, 5e-2 m/s^2)
    assert np.max(np.abs(g_on[:n] - g_off[:n])) < 1e-6
    assert np.max(np.abs(a_on[:n] - a_off[:n])) < 1e-4


def test_same_seed_same_fixes_other_seed_other_fixes():
    a = [f for o in _default_flight(True, 21) for f in o.gnss]
    b = [f for o in _default_flight(True, 21) for f in o.gnss]
    c = [f for o in _default_flight(True, 22) for f in o.gnss]
    assert len(a) == len(b) > 0
    for fa, fb in zip(a, b, strict=True):
        assert fa.t_s == fb.t_s and fa.publish_t_s == fb.publish_t_s
        assert fa.p_n.tobytes() == fb.p_n.tobytes() and fa.v_n.tobytes() == fb.v_n.tobytes()
    assert not np.allclose(np.array([f.p_n for f in a]), np.array([f.p_n for f in c[: len(a)]]))
