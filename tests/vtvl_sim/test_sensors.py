"""Tests of the IMU and barometer models (paper eqs. 82-86) and of the sample-time grid.

Statistical checks use fixed seeds, but every bound is derived from the sample size: a z-test for a mean
and a chi-square interval for a variance, both at a two-sided false-alarm probability of ``ALPHA``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import stats

from vtvl_common.earth import EARTH_RATE_RAD_S, earth_rate_n
from vtvl_common.timing import sample_times
from vtvl_common.vehicle.config import AtmosphereConfig, BaroConfig, ImuConfig
from vtvl_sim.sensors import BaroModel, ImuModel

G = 9.80665
ALPHA = 1e-9  # two-sided false-alarm probability of each statistical check
Z = stats.norm.isf(ALPHA / 2)  # ~6.1
UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])
AT_REST_F = np.array([0.0, 0.0, G])  # specific force at rest upright: +g along body z (nose up)


def assert_mean(samples: np.ndarray, expected: np.ndarray, std: float) -> None:
    """z-test of the per-axis sample mean of independent samples with known standard deviation."""
    n = samples.shape[0]
    bound = Z * std / math.sqrt(n)
    err = np.abs(samples.mean(axis=0) - expected)
    assert np.all(err <= bound), f"mean error {err} exceeds {bound}"


def assert_std(samples: np.ndarray, std: float) -> None:
    """Chi-square interval of the per-axis sample variance (mean estimated: n - 1 degrees of freedom)."""
    n = samples.shape[0]
    lo = stats.chi2.ppf(ALPHA / 2, n - 1) / (n - 1) * std**2
    hi = stats.chi2.isf(ALPHA / 2, n - 1) / (n - 1) * std**2
    var = np.atleast_1d(samples.var(axis=0, ddof=1))
    assert np.all((var >= lo) & (var <= hi)), f"variance {var} outside [{lo}, {hi}]"


def run_imu(imu: ImuModel, n: int, q=UPRIGHT, omega=None, f=AT_REST_F):
    omega = np.zeros(3) if omega is None else omega
    gyro = np.empty((n, 3))
    accel = np.empty((n, 3))
    for i in range(n):
        gyro[i], accel[i] = imu.sample(q, omega, f)
    return gyro, accel


# --------------------------------------------------------------------------------------------- earth rate


@pytest.mark.parametrize("lat_deg", [-80.0, -30.0, 0.0, 52.0, 90.0])
def test_earth_rate_is_the_polar_axis_in_enu(lat_deg):
    lat = math.radians(lat_deg)
    w = earth_rate_n(lat)
    assert np.linalg.norm(w) == pytest.approx(7.2921159e-5, rel=1e-12)
    assert w[0] == 0.0  # no east component
    # the earth axis points north and is elevated above the horizon by the latitude
    assert math.atan2(w[2], w[1]) == pytest.approx(lat, abs=1e-12)


def test_earth_rate_at_the_pole_is_the_papers_eq84():
    np.testing.assert_allclose(earth_rate_n(math.pi / 2), [0.0, 0.0, 7.29e-5], rtol=0, atol=3e-8)


# ---------------------------------------------------------------------------------------------- IMU noise


def test_imu_noise_std_and_bias_match_configuration():
    cfg = ImuConfig(
        gyro_bias_rad_s=(0.002, -0.001, 0.0015),
        gyro_bias_turn_on_std_rad_s=0.0,
        accel_bias_m_s2=(0.03, -0.02, 0.04),
        accel_bias_turn_on_std_m_s2=0.0,
    )
    lat = math.radians(52.0)
    imu = ImuModel(cfg, lat, np.random.default_rng(11))
    n = 40_000
    gyro, accel = run_imu(imu, n)
    np.testing.assert_array_equal(imu.gyro_bias_b, cfg.gyro_bias_rad_s)  # no turn-on part configured
    np.testing.assert_array_equal(imu.accel_bias_b, cfg.accel_bias_m_s2)
    assert_mean(gyro, np.array(cfg.gyro_bias_rad_s) + earth_rate_n(lat), cfg.gyro_noise_std_rad_s)
    assert_mean(accel, np.array(cfg.accel_bias_m_s2) + AT_REST_F, cfg.accel_noise_std_m_s2)
    assert_std(gyro, cfg.gyro_noise_std_rad_s)
    assert_std(accel, cfg.accel_noise_std_m_s2)
    # axes are independent: sample correlation of x and y bounded by a z-test on Fisher's z
    r = np.corrcoef(gyro[:, 0], accel[:, 1])[0, 1]
    assert abs(np.arctanh(r)) <= Z / math.sqrt(n - 3)


def test_gyro_at_rest_reads_earth_rate():
    """Low-noise, bias-free gyro upright on the pad: the mean is the earth rate (eq. 83), resolvable at 1000 sigma."""
    lat = math.radians(52.0)
    std = 1e-6
    cfg = ImuConfig(gyro_noise_std_rad_s=std, gyro_bias_rad_s=(0.0, 0.0, 0.0), gyro_bias_turn_on_std_rad_s=0.0)
    gyro, _ = run_imu(ImuModel(cfg, lat, np.random.default_rng(3)), 5000)
    expected = EARTH_RATE_RAD_S * np.array([0.0, math.cos(lat), math.sin(lat)])  # upright: body = ENU
    assert_mean(gyro, expected, std)
    assert np.all(np.abs(gyro.mean(axis=0)[1:] - expected[1:]) < 0.01 * EARTH_RATE_RAD_S)


def test_accelerometer_at_rest_reads_plus_g_along_body_z():
    cfg = ImuConfig(accel_bias_m_s2=(0.0, 0.0, 0.0), accel_bias_turn_on_std_m_s2=0.0)
    _, accel = run_imu(ImuModel(cfg, 0.5, np.random.default_rng(5)), 20_000)
    assert_mean(accel, np.array([0.0, 0.0, G]), cfg.accel_noise_std_m_s2)


def test_rotated_attitude_rotates_earth_rate():
    lat = math.radians(40.0)
    s, c = math.sin(lat), math.cos(lat)
    cfg = ImuConfig(
        gyro_noise_std_rad_s=0.0,
        gyro_bias_rad_s=(0.0, 0.0, 0.0),
        gyro_bias_turn_on_std_rad_s=0.0,
        accel_noise_std_m_s2=0.0,
        accel_bias_m_s2=(0.0, 0.0, 0.0),
        accel_bias_turn_on_std_m_s2=0.0,
    )
    imu = ImuModel(cfg, lat, np.random.default_rng(0))
    # +90 deg about body x: body y points up (n z), body z points south (-n y)
    q = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])
    f = np.array([0.1, G, -0.3])
    gyro, accel = imu.sample(q, np.zeros(3), f)
    np.testing.assert_allclose(gyro, EARTH_RATE_RAD_S * np.array([0.0, s, -c]), rtol=0, atol=1e-18)
    np.testing.assert_allclose(accel, f, rtol=0, atol=0)  # specific force is already in body axes
    # +90 deg about n z (yaw left): body x points north, body y points west
    q = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    omega = np.array([0.1, -0.2, 0.3])
    gyro, _ = imu.sample(q, omega, f)
    np.testing.assert_allclose(gyro, omega + EARTH_RATE_RAD_S * np.array([c, 0.0, s]), rtol=0, atol=1e-17)


def test_arbitrary_attitude_preserves_earth_rate_geometry():
    lat = math.radians(-33.0)
    cfg = ImuConfig(gyro_noise_std_rad_s=0.0, gyro_bias_rad_s=(0.0, 0.0, 0.0), gyro_bias_turn_on_std_rad_s=0.0)
    imu = ImuModel(cfg, lat, np.random.default_rng(0))
    rng = np.random.default_rng(99)
    for _ in range(50):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        gyro, _ = imu.sample(q, np.zeros(3), AT_REST_F)
        w, x, y, z = q
        nose_n = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])  # body z in n
        assert np.linalg.norm(gyro) == pytest.approx(EARTH_RATE_RAD_S, rel=1e-12)
        assert gyro[2] == pytest.approx(
            EARTH_RATE_RAD_S * float(nose_n @ [0.0, math.cos(lat), math.sin(lat)]), abs=1e-17
        )


def test_range_clipping():
    cfg = ImuConfig()
    gyro, accel = ImuModel(cfg, 0.9, np.random.default_rng(1)).sample(
        UPRIGHT, np.array([100.0, -100.0, 1.0]), np.array([500.0, -1000.0, G])
    )
    assert gyro[0] == cfg.gyro_range_rad_s and gyro[1] == -cfg.gyro_range_rad_s
    assert abs(gyro[2] - 1.0) < 10 * cfg.gyro_noise_std_rad_s + 0.01
    assert accel[0] == cfg.accel_range_m_s2 and accel[1] == -cfg.accel_range_m_s2
    assert abs(accel[2] - G) < 10 * cfg.accel_noise_std_m_s2 + 0.1


def test_turn_on_bias_statistics_and_constancy():
    g_std, a_std = 0.01, 0.2
    cfg = ImuConfig(gyro_bias_turn_on_std_rad_s=g_std, accel_bias_turn_on_std_m_s2=a_std)
    m = 3000
    seeds = np.random.SeedSequence(2024).spawn(m)
    gb = np.empty((m, 3))
    ab = np.empty((m, 3))
    for i, ss in enumerate(seeds):
        imu = ImuModel(cfg, 0.0, np.random.default_rng(ss))
        gb[i], ab[i] = imu.gyro_bias_b, imu.accel_bias_b
    assert_mean(gb, np.array(cfg.gyro_bias_rad_s), g_std)
    assert_mean(ab, np.array(cfg.accel_bias_m_s2), a_std)
    assert_std(gb, g_std)
    assert_std(ab, a_std)
    # within one run the drawn bias is constant: the sample mean is that run's bias, not the fixed part
    imu = ImuModel(cfg, 0.0, np.random.default_rng(7))
    gyro, accel = run_imu(imu, 20_000)
    assert_mean(gyro, imu.gyro_bias_b + earth_rate_n(0.0), cfg.gyro_noise_std_rad_s)
    assert_mean(accel, imu.accel_bias_b + AT_REST_F, cfg.accel_noise_std_m_s2)


def test_same_seed_same_samples_and_fixed_draw_order():
    cfg = ImuConfig(gyro_bias_turn_on_std_rad_s=0.01)
    a = ImuModel(cfg, 0.7, np.random.default_rng(123))
    b = ImuModel(cfg, 0.7, np.random.default_rng(123))
    c = ImuModel(cfg, 0.7, np.random.default_rng(124))
    ga, aa = run_imu(a, 200)
    gb, ab = run_imu(b, 200)
    gc, _ = run_imu(c, 200)
    np.testing.assert_array_equal(ga, gb)
    np.testing.assert_array_equal(aa, ab)
    assert not np.array_equal(ga, gc)
    # draws do not depend on the noise level: a noiseless gyro leaves the accelerometer stream unchanged
    d = ImuModel(replace(cfg, gyro_noise_std_rad_s=0.0), 0.7, np.random.default_rng(123))
    gd, ad = run_imu(d, 200)
    np.testing.assert_array_equal(ad, aa)
    np.testing.assert_allclose(gd, np.tile(d.gyro_bias_b + earth_rate_n(0.7), (200, 1)), rtol=0, atol=1e-18)
    np.testing.assert_array_equal(d.gyro_bias_b, a.gyro_bias_b)


# ------------------------------------------------------------------------------------------------ barometer


def isa_troposphere_pa(h_m: float, p0: float, t0: float) -> float:
    """Independent reference: ISA troposphere (lapse 6.5 K/km), p = p0 (1 - L h / T0)^(g0 M / (R L))."""
    lapse, r_air = 0.0065, 287.05287  # ISA: R = R* / M = 8.31432 / 0.0289644 J/(kg K)
    return p0 * (1.0 - lapse * h_m / t0) ** (G / (r_air * lapse))


@pytest.mark.parametrize("pad_m, z_m", [(0.0, 0.0), (0.0, 120.0), (1500.0, 35.0), (-200.0, 10.0)])
def test_baro_noise_free_is_isa_pressure(pad_m, z_m):
    atm = AtmosphereConfig(pad_altitude_m=pad_m, sea_level_pressure_pa=101000.0, sea_level_temperature_k=293.0)
    baro = BaroModel(BaroConfig(noise_std_pa=0.0), atm, np.random.default_rng(0))
    # 0.05 Pa (~4 mm of height): rounding of the constants only
    assert baro.sample(z_m) == pytest.approx(isa_troposphere_pa(pad_m + z_m, 101000.0, 293.0), abs=0.05)


def test_baro_obeys_hydrostatics():
    """dp/dz = -rho g with rho = p M / (R T): an independent physical check of eq. 86."""
    atm = AtmosphereConfig(pad_altitude_m=800.0)
    baro = BaroModel(BaroConfig(noise_std_pa=0.0), atm, np.random.default_rng(0))
    z, dz = 50.0, 0.01
    dpdz = (baro.true_pressure(z + dz) - baro.true_pressure(z - dz)) / (2 * dz)
    temp = atm.sea_level_temperature_k - 0.0065 * (atm.pad_altitude_m + z)
    rho = baro.true_pressure(z) / (287.05287 * temp)
    assert dpdz == pytest.approx(-rho * G, rel=1e-4)


def test_baro_mean_and_noise_std():
    cfg = BaroConfig()
    atm = AtmosphereConfig(pad_altitude_m=300.0)
    baro = BaroModel(cfg, atm, np.random.default_rng(17))
    n, z = 40_000, 75.0
    p = np.array([baro.sample(z) for _ in range(n)])
    reference = isa_troposphere_pa(375.0, atm.sea_level_pressure_pa, atm.sea_level_temperature_k)
    assert abs(p.mean() - reference) <= Z * cfg.noise_std_pa / math.sqrt(n) + 0.05
    assert_std(p[:, None], cfg.noise_std_pa)


def test_baro_same_seed_identical():
    a = BaroModel(BaroConfig(), AtmosphereConfig(), np.random.default_rng(5))
    b = BaroModel(BaroConfig(), AtmosphereConfig(), np.random.default_rng(5))
    assert [a.sample(1.0) for _ in range(100)] == [b.sample(1.0) for _ in range(100)]


# --------------------------------------------------------------------------------------------- sample grid


@pytest.mark.parametrize("rate_hz", [200.0, 50.0, 333.0, 1000.0 / 3.0, 7.0, 2000.0])
@pytest.mark.parametrize("accumulate", [False, True])
def test_sample_times_partition_the_grid(rate_hz, accumulate):
    tick, n_ticks = 0.02, 100_000
    if accumulate:  # a careless caller that sums the tick: the windows must still partition the grid
        t = np.concatenate([[0.0], np.cumsum(np.full(n_ticks, tick))])
    else:
        t = np.arange(n_ticks + 1) * tick
    chunks = [sample_times(t[k], t[k + 1], rate_hz) for k in range(n_ticks)]
    allt = np.concatenate(chunks)
    k_last = math.floor(2000.0 * rate_hz + 1e-9)  # grid points in (0, 2000 s]
    expected = np.arange(1, k_last + 1) / rate_hz
    assert allt.shape == expected.shape  # none lost, none duplicated
    np.testing.assert_array_equal(allt, expected)  # exactly k / rate: no drift
    # every sample lies in its window (t0, t1] up to the grid tolerance
    for k in range(0, n_ticks, 997):
        if chunks[k].size:
            assert chunks[k][0] > t[k] - 1e-4 / rate_hz and chunks[k][-1] <= t[k + 1] + 1e-4 / rate_hz


def test_sample_times_commensurate_rate_has_constant_count_and_stamps_tick_end():
    tick = 0.02
    for k in range(0, 100_000, 101):
        s = sample_times(k * tick, (k + 1) * tick, 200.0)
        assert s.size == 4
        assert s[-1] == pytest.approx((k + 1) * tick, abs=1e-9)
        np.testing.assert_allclose(np.diff(s), 0.005, atol=1e-9)


def test_sample_times_edge_cases():
    assert sample_times(0.0, 0.0, 200.0).size == 0
    assert sample_times(0.0, 0.004, 200.0).size == 0  # before the first grid point
    np.testing.assert_array_equal(sample_times(0.0, 0.005, 200.0), [0.005])  # t1 included, t0 excluded
    with pytest.raises(ValueError):
        sample_times(0.0, 1.0, 0.0)
