"""Measurement models shared by the filters: barometer (eq. 86), its derivative and inverse, GNSS Jacobians,
the rangefinder's slant range and Jacobian, IMU process-noise densities."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from vtvl_common.quaternion import exp_rotvec
from vtvl_common.ranging import BEAM_DOWN_B
from vtvl_nav.config import NavImuConfig
from vtvl_nav.measurements import (
    H_POS,
    H_VEL,
    baro_dpdz,
    baro_height,
    baro_pressure,
    imu_noise_variances,
    range_model,
    white_noise_psd,
)
from vtvl_nav.riekf import inject

P0, T0 = 101325.0, 288.15


@pytest.mark.parametrize(
    ("h_m", "p_ref_pa"),
    # US Standard Atmosphere 1976 table values (geopotential altitude)
    [(0.0, 101325.0), (1000.0, 89874.6), (5000.0, 54019.9), (11000.0, 22632.0), (15000.0, 12044.6)],
)
def test_baro_pressure_matches_standard_atmosphere_table(h_m, p_ref_pa):
    # split into pad altitude + height above the pad: only the sum matters
    assert baro_pressure(h_m - 100.0, 100.0, P0, T0) == pytest.approx(p_ref_pa, rel=2e-5)


@pytest.mark.parametrize("z_m", [-50.0, 0.0, 0.2, 120.0, 3000.0, 10999.0, 11001.0, 14000.0])
@pytest.mark.parametrize("pad_m", [0.0, 1500.0])
def test_baro_dpdz_matches_finite_differences(z_m, pad_m):
    h = 1e-3
    if pad_m + z_m > 10999.0 and pad_m + z_m < 11001.0:
        pytest.skip("kink of the ISA profile at the tropopause")
    fd = (baro_pressure(z_m + h, pad_m, P0, T0) - baro_pressure(z_m - h, pad_m, P0, T0)) / (2 * h)
    assert baro_dpdz(z_m, pad_m, P0, T0) == pytest.approx(fd, rel=1e-7)


def test_baro_dpdz_is_hydrostatic_at_sea_level():
    # dp/dz = -rho g0 with the ISA sea-level density 1.225 kg/m^3
    assert baro_dpdz(0.0, 0.0, P0, T0) == pytest.approx(-1.225 * 9.80665, rel=1e-4)


@pytest.mark.parametrize("z_m", [-100.0, 0.0, 0.2, 116.0, 8000.0, 12500.0])
def test_baro_height_inverts_baro_pressure(z_m):
    p = baro_pressure(z_m, 250.0, 100500.0, 295.0)
    assert baro_height(p, 250.0, 100500.0, 295.0) == pytest.approx(z_m, abs=1e-8)


def test_position_and_velocity_jacobians_match_finite_differences():
    rng = np.random.default_rng(3)
    x = np.zeros(16)
    x[0:6] = rng.normal(size=6) * 10
    x[6:10] = exp_rotvec(rng.normal(size=3))
    x[10:16] = rng.normal(size=6) * 0.01
    h = 1e-6
    Jp = np.zeros((3, 15))
    Jv = np.zeros((3, 15))
    for i in range(15):
        d = np.zeros(15)
        d[i] = h
        xp, xm = inject(x, d), inject(x, -d)
        Jp[:, i] = (xp[0:3] - xm[0:3]) / (2 * h)
        Jv[:, i] = (xp[3:6] - xm[3:6]) / (2 * h)
    np.testing.assert_allclose(Jp, H_POS, atol=1e-8)
    np.testing.assert_allclose(Jv, H_VEL, atol=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_range_jacobian_matches_finite_differences_of_the_error_injection(seed):
    """``∂ρ/∂δx`` against central differences of ``ρ(x ⊕ δx)`` (the n-frame attitude error of eq. 91), at tilts
    up to ~35° and a sensor off the centre line; a wrong sign or frame of the attitude columns fails here."""
    rng = np.random.default_rng(seed)
    x = np.zeros(16)
    x[0:3] = [rng.normal() * 3, rng.normal() * 3, rng.uniform(0.5, 10.0)]
    x[3:6] = rng.normal(size=3)
    tilt = rng.normal(size=2) * 0.3
    x[6:10] = exp_rotvec(np.array([tilt[0], tilt[1], rng.uniform(-3, 3)]))
    lever = np.array([0.03, -0.05, -0.17]) + rng.normal(size=3) * 0.02
    rho, H = range_model(x[0:3], x[6:10], lever, BEAM_DOWN_B)
    assert H.shape == (1, 15) and np.isfinite(rho)
    h = 1e-6
    J = np.zeros(15)
    for i in range(15):
        d = np.zeros(15)
        d[i] = h
        xp, xm = inject(x, d), inject(x, -d)
        rp = range_model(xp[0:3], xp[6:10], lever, BEAM_DOWN_B)[0]
        rm = range_model(xm[0:3], xm[6:10], lever, BEAM_DOWN_B)[0]
        J[i] = (rp - rm) / (2 * h)
    np.testing.assert_allclose(H[0], J, atol=1e-7)
    assert np.all(H[0, 3:6] == 0.0) and np.all(H[0, 9:] == 0.0)  # no velocity or bias dependence
    assert H[0, 2] >= 1.0  # 1/cos(tilt): a higher estimate predicts a longer range


def test_range_upright_is_height_plus_lever_and_upside_down_is_unusable():
    up = np.array([1.0, 0.0, 0.0, 0.0])
    rho, H = range_model(np.array([0.0, 0.0, 2.0]), up, np.array([0.0, 0.05, -0.17]), BEAM_DOWN_B)
    assert rho == pytest.approx(1.83)
    np.testing.assert_allclose(H[0, 0:3], [0.0, 0.0, 1.0])
    flipped = exp_rotvec(np.array([3.0, 0.0, 0.0]))
    rho, H = range_model(np.array([0.0, 0.0, 2.0]), flipped, np.zeros(3), BEAM_DOWN_B)
    assert rho == np.inf and not H.any()


def test_white_noise_psd_gives_the_variance_of_integrated_samples():
    """Integrating n samples of per-sample std σ (held for 1/rate each) has variance N n / rate."""
    rate, sigma, n, runs = 200.0, 0.003, 50, 4000
    rng = np.random.default_rng(7)
    angle = rng.normal(0.0, sigma, size=(runs, n)).sum(axis=1) / rate
    expected = white_noise_psd(sigma, rate) * n / rate
    s = runs * np.mean(angle**2) / expected
    lo, hi = chi2.ppf([0.0005, 0.9995], runs)
    assert lo < s < hi


def test_imu_noise_variances_scale_with_the_true_dt():
    cfg = NavImuConfig()
    dt = 1.0 / cfg.rate_hz
    v1 = imu_noise_variances(dt, cfg)
    # one nominal interval: the variance of one sample's increment, (σ dt)^2
    assert v1[0] == pytest.approx((cfg.gyro_noise_std_rad_s * dt) ** 2)
    assert v1[1] == pytest.approx((cfg.accel_noise_std_m_s2 * dt) ** 2)
    assert v1[2] == pytest.approx(cfg.gyro_bias_walk_rad_s_sqrt_s**2 * dt)
    assert v1[3] == pytest.approx(cfg.accel_bias_walk_m_s2_sqrt_s**2 * dt)
    v7 = imu_noise_variances(7 * dt, cfg)  # a gap: linear in the real interval
    np.testing.assert_allclose(v7, 7 * np.array(v1))
