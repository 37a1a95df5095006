"""Tests of the wind model: steady power-law wind, Dryden turbulence (MIL-F-8785C low altitude), 1-cosine gust.

Turbulence statistics are checked against the standard's analytic correlation functions with bounds derived
from the sample size and the (analytic) correlation of the samples: the variance of a sample variance,
sample mean and sample autocorrelation of a stationary Gaussian sequence (Bartlett's formula), each at a
two-sided false-alarm probability ``ALPHA``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy import stats

from vtvl_common.vehicle.config import WindConfig
from vtvl_sim.wind import WindModel, _second_order_step, dryden_scales, steady_wind_n

ALPHA = 1e-9
Z = stats.norm.isf(ALPHA / 2)
FT = 0.3048


def spec_scales(h_m: float, sigma_w: float):
    """MIL-F-8785C low-altitude Dryden scales, written in feet as in the standard (10 ft <= h <= 1000 ft)."""
    h = min(max(h_m / FT, 10.0), 1000.0)
    l_u_ft = h / (0.177 + 0.000823 * h) ** 1.2
    sigma_u = sigma_w / (0.177 + 0.000823 * h) ** 0.4
    return l_u_ft * FT, h * FT, sigma_u


def rho_first(tau):
    """Dryden longitudinal correlation R_u(ξ)/σ² = exp(-ξ/L), τ = ξ/L."""
    return np.exp(-np.abs(tau))


def rho_second(tau):
    """Dryden lateral/vertical correlation R(ξ)/σ² = (1 - ξ/(2L)) exp(-ξ/L)."""
    a = np.abs(tau)
    return (1.0 - 0.5 * a) * np.exp(-a)


def sample_acf(x: np.ndarray, k: int) -> float:
    """Autocorrelation at lag k of a known-zero-mean sequence."""
    return float(np.dot(x[:-k], x[k:]) / np.dot(x, x))


def bartlett_std(rho, k: int, n: int, j_max: int) -> float:
    """Standard deviation of the sample autocorrelation at lag k (Bartlett's formula)."""
    j = np.arange(-j_max, j_max + 1)
    r = rho(j)
    rk = rho(np.array([k]))[0]
    terms = rho(j + k) + rho(j - k) - 2.0 * rk * r
    return math.sqrt(float(np.sum(terms**2)) / n)


def run_wind(model: WindModel, n: int, altitude_m: float, airspeed_m_s: float) -> np.ndarray:
    out = np.empty((n, 3))
    for i in range(n):
        out[i] = model.step(i * model.dt_s, altitude_m, airspeed_m_s)
    return out


# ------------------------------------------------------------------------------------------------- steady


def test_wind_from_north_blows_toward_minus_y():
    cfg = WindConfig(speed_m_s=5.0, from_direction_rad=0.0, shear_exponent=0.0, turbulence="none")
    w = WindModel(cfg, np.random.default_rng(0), 0.02).step(0.0, 10.0, 0.0)
    np.testing.assert_allclose(w, [0.0, -5.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "from_deg, expected",
    [
        (90.0, [-1.0, 0.0, 0.0]),
        (180.0, [0.0, 1.0, 0.0]),
        (270.0, [1.0, 0.0, 0.0]),
        (45.0, [-(0.5**0.5), -(0.5**0.5), 0.0]),
    ],
)
def test_wind_direction_compass(from_deg, expected):
    cfg = WindConfig(speed_m_s=3.0, from_direction_rad=math.radians(from_deg), shear_exponent=0.0, turbulence="none")
    w = WindModel(cfg, np.random.default_rng(0), 0.02).step(0.0, 1.0, 0.0)
    np.testing.assert_allclose(w, 3.0 * np.array(expected), atol=1e-12)


def test_shear_power_law_profile():
    cfg = WindConfig(speed_m_s=6.0, reference_height_m=10.0, shear_exponent=0.2, turbulence="none")
    model = WindModel(cfg, np.random.default_rng(0), 0.02)
    heights = np.array([0.5, 2.0, 10.0, 40.0, 160.0])
    speeds = np.array([np.linalg.norm(model.step(0.0, h, 0.0)) for h in heights])
    assert speeds[2] == pytest.approx(6.0, rel=1e-12)  # reference height
    slope = np.polyfit(np.log(heights), np.log(speeds), 1)[0]  # log-log slope is the exponent
    assert slope == pytest.approx(0.2, abs=1e-12)
    assert speeds[3] / speeds[2] == pytest.approx(4.0**0.2, rel=1e-12)
    assert np.all(model.step(0.0, 0.0, 0.0) == 0.0) and np.all(model.step(0.0, -1.0, 0.0) == 0.0)
    uniform = steady_wind_n(6.0, 0.0, 10.0, 0.0, 0.0)
    np.testing.assert_allclose(uniform, [0.0, -6.0, 0.0], atol=1e-12)


# --------------------------------------------------------------------------------------------------- gust


def test_one_minus_cosine_gust_peak_and_timing():
    amp = np.array([1.0, -2.0, 3.0])
    cfg = WindConfig(turbulence="none", gust_start_s=2.0, gust_duration_s=1.0, gust_amplitude_m_s=tuple(amp))
    dt = 0.001
    model = WindModel(cfg, np.random.default_rng(0), dt)
    t = np.arange(4001) * dt
    w = np.array([model.step(ti, 20.0, 10.0) for ti in t])
    k_peak = int(np.argmax(np.linalg.norm(w, axis=1)))
    assert t[k_peak] == pytest.approx(2.5, abs=dt / 2)  # peak at mid-duration
    np.testing.assert_allclose(w[k_peak], amp, rtol=1e-12)  # peak is the amplitude
    assert np.all(w[t < 2.0] == 0.0) and np.all(w[t > 3.0 + 1e-12] == 0.0)
    np.testing.assert_allclose(w[2250], amp / 2, rtol=1e-9)  # quarter duration: half amplitude
    inside = (t >= 2.0) & (t <= 3.0)
    mean_on = np.trapezoid(w[inside], t[inside], axis=0) / 1.0
    np.testing.assert_allclose(mean_on, amp / 2, rtol=1e-6)  # mean of 1-cos over its period: half the peak


def test_no_gust_when_start_negative():
    cfg = WindConfig(turbulence="none", gust_start_s=-1.0, gust_amplitude_m_s=(5.0, 5.0, 5.0))
    model = WindModel(cfg, np.random.default_rng(0), 0.02)
    assert all(np.all(model.step(t, 10.0, 5.0) == 0.0) for t in np.arange(0.0, 5.0, 0.02))


# --------------------------------------------------------------------------------------- exact discretisation


@pytest.mark.parametrize("h", [1e-7, 1e-4, 0.03, 0.5, 0.51, 2.0, 8.0])
def test_second_order_filter_discretisation_is_exact(h):
    """Φ = expm(A h) and Q_d = ∫ e^{Aσ} B q Bᵀ e^{Aᵀσ} dσ (Van Loan), and the unit stationary covariance is kept."""
    a = np.array([[0.0, 1.0], [-1.0, -2.0]])
    bqb = np.array([[0.0, 0.0], [0.0, 4.0]])
    phi, chol = _second_order_step(h)
    np.testing.assert_allclose(phi, scipy.linalg.expm(a * h), rtol=1e-12, atol=1e-15)
    q = chol @ chol.T
    if h <= 2.0:  # Van Loan's block exponential loses accuracy for large h (it contains e^{+h})
        van_loan = scipy.linalg.expm(np.block([[-a, bqb], [np.zeros((2, 2)), a.T]]) * h)
        q_ref = van_loan[2:, 2:].T @ van_loan[:2, 2:]
        np.testing.assert_allclose(q, q_ref, rtol=1e-7, atol=1e-300)
    if h <= 1e-4:  # leading terms of the integral: 4h³/3, 2h², 4h
        np.testing.assert_allclose([q[0, 0], q[0, 1], q[1, 1]], [4 * h**3 / 3, 2 * h**2, 4 * h], rtol=5 * h)
    # continuous Lyapunov: A P + P Aᵀ + B q Bᵀ = 0 has P = I, so Φ Φᵀ + Q_d = I
    np.testing.assert_allclose(scipy.linalg.solve_continuous_lyapunov(a, -bqb), np.eye(2), atol=1e-12)
    np.testing.assert_allclose(phi @ phi.T + q, np.eye(2), atol=1e-12)


# ------------------------------------------------------------------------------------------ Dryden statistics


def test_dryden_scales_follow_the_standard():
    for h in [3.048, 10.0, 50.0, 150.0, 304.8]:
        l_u, l_w, s_u, s_w = dryden_scales(h, 0.7)
        ref = spec_scales(h, 0.7)
        assert (l_u, l_w, s_u) == pytest.approx(ref, rel=1e-12) and s_w == 0.7
    assert dryden_scales(0.5, 1.0) == dryden_scales(10 * FT, 1.0)  # clamped to the 10 ft floor
    assert dryden_scales(2000.0, 1.0) == dryden_scales(1000 * FT, 1.0)  # and the 1000 ft ceiling
    l_u, l_w, s_u, _ = dryden_scales(1000 * FT, 1.0)
    assert l_u == pytest.approx(l_w, rel=2e-3) and s_u == pytest.approx(1.0, rel=1e-3)  # isotropic at 1000 ft


@pytest.mark.parametrize("altitude_m, airspeed_m_s, dt_s", [(5.0, 30.0, 0.1), (50.0, 80.0, 0.1)])
def test_dryden_variance_and_correlation_length(altitude_m, airspeed_m_s, dt_s):
    sigma_w, speed, alpha = 0.8, 3.0, 0.14
    cfg = WindConfig(speed_m_s=speed, from_direction_rad=0.0, shear_exponent=alpha, turbulence_intensity_m_s=sigma_w)
    n = 300_000
    w = run_wind(WindModel(cfg, np.random.default_rng(2024), dt_s), n, altitude_m, airspeed_m_s)
    steady = np.array([0.0, -speed * (altitude_m / 10.0) ** alpha, 0.0])  # from north: toward -y
    turb = w - steady
    l_u, l_w, sigma_u = spec_scales(altitude_m, sigma_w)
    # wind from north: u (downwind) = -y, v (left of downwind) = +x, w = +z
    comps = {
        "u": (-turb[:, 1], sigma_u, l_u, rho_first),
        "v": (turb[:, 0], sigma_u, l_u, rho_second),
        "w": (turb[:, 2], sigma_w, l_w, rho_second),
    }
    for name, (x, sigma, length, rho) in comps.items():
        step_tau = dt_s * airspeed_m_s / length  # distance flown per tick over L
        j_max = int(40.0 / step_tau) + 10
        lags = np.arange(-j_max, j_max + 1) * step_tau
        r = rho(lags)
        # mean: Var(x̄) = σ²/n Σ ρ_j
        assert abs(x.mean()) <= Z * sigma * math.sqrt(float(np.sum(r)) / n), name
        # variance (known mean): Var(s²) = 2 σ⁴ / n Σ ρ_j²
        var_sd = sigma**2 * math.sqrt(2.0 * float(np.sum(r**2)) / n)
        assert abs(np.mean(x**2) - sigma**2) <= Z * var_sd, name
        # autocorrelation at lags near ξ = L/2, L, 2L (analytic correlation of the standard)
        for tau in (0.5, 1.0, 2.0):
            k = max(1, round(tau / step_tau))
            rho_k = float(rho(np.array([k * step_tau]))[0])
            sd = bartlett_std(lambda jj, s=step_tau, f=rho: f(jj * s), k, n, j_max)
            assert abs(sample_acf(x, k) - rho_k) <= Z * sd, (name, tau, sample_acf(x, k), rho_k)
    # first-order u: the lag-1 regression coefficient is exp(-V dt / L_u), sd sqrt((1 - φ²)/n)
    x = -turb[:, 1]
    phi = math.exp(-dt_s * airspeed_m_s / l_u)
    assert abs(sample_acf(x, 1) - phi) <= Z * math.sqrt((1 - phi**2) / n)


def test_dryden_time_scale_uses_airspeed():
    """Doubling the airspeed halves the correlation time: lag 2k at V equals lag k at 2V, same seed."""
    cfg = WindConfig(speed_m_s=0.0, turbulence_intensity_m_s=1.0)
    n, dt, h = 100_000, 0.05, 8.0
    slow = run_wind(WindModel(cfg, np.random.default_rng(1), dt), n, h, 10.0)[:, 1]
    fast = run_wind(WindModel(cfg, np.random.default_rng(1), dt), n, h, 20.0)[:, 1]
    l_u = spec_scales(h, 1.0)[0]
    for x, v in ((slow, 10.0), (fast, 20.0)):
        phi = math.exp(-dt * v / l_u)
        assert abs(sample_acf(x, 1) - phi) <= Z * math.sqrt((1 - phi**2) / n)
    # airspeed below the floor acts as the floor (frozen turbulence needs a convection speed)
    a = run_wind(WindModel(cfg, np.random.default_rng(9), dt), 50, h, 0.0)
    b = run_wind(WindModel(cfg, np.random.default_rng(9), dt), 50, h, 1.0)
    np.testing.assert_array_equal(a, b)


def test_dryden_is_stationary_from_the_first_tick():
    """Over independent runs the first sample already has the stationary variance (chi-square, n dof)."""
    cfg = WindConfig(speed_m_s=0.0, turbulence_intensity_m_s=1.2)
    m, h = 4000, 20.0
    first = np.array([WindModel(cfg, np.random.default_rng(s), 0.02).step(0.0, h, 15.0) for s in range(m)])
    _, _, sigma_u = spec_scales(h, 1.2)
    for col, sigma in ((0, sigma_u), (1, sigma_u), (2, 1.2)):
        stat = float(np.sum(first[:, col] ** 2)) / sigma**2
        assert stats.chi2.ppf(ALPHA / 2, m) <= stat <= stats.chi2.isf(ALPHA / 2, m)


def test_same_seed_identical_and_turbulence_off_is_deterministic():
    cfg = WindConfig(speed_m_s=4.0, turbulence_intensity_m_s=0.5, gust_start_s=0.3, gust_amplitude_m_s=(1.0, 0.0, 0.0))
    a = run_wind(WindModel(cfg, np.random.default_rng(77), 0.02), 500, 12.0, 9.0)
    b = run_wind(WindModel(cfg, np.random.default_rng(77), 0.02), 500, 12.0, 9.0)
    c = run_wind(WindModel(cfg, np.random.default_rng(78), 0.02), 500, 12.0, 9.0)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    for off in (WindConfig(speed_m_s=4.0, turbulence="none", turbulence_intensity_m_s=0.5), WindConfig(speed_m_s=4.0)):
        w = run_wind(WindModel(off, np.random.default_rng(1), 0.02), 100, 12.0, 9.0)
        np.testing.assert_allclose(w, np.tile(steady_wind_n(4.0, 0.0, 10.0, 0.14, 12.0), (100, 1)), atol=0)
