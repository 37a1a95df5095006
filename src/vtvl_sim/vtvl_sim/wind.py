"""Wind: steady power-law profile, seeded Dryden turbulence and a 1-cosine discrete gust.

The air velocity in the navigation frame (ENU) is

    w^n(t, h) = w_steady(h) + R_tn · σ(h) ⊙ y(t) + w_gust(t)

* steady wind (power law): speed ``V_ref (h / h_ref)^α`` (0 for ``h <= 0``), blowing *from* the direction
  ``ψ`` measured clockwise from north (+y), i.e. toward ``-[sin ψ, cos ψ, 0]``: a wind from the north blows
  toward -y;
* Dryden turbulence, MIL-F-8785C / MIL-HDBK-1797 low-altitude form (below 1000 ft): components u (along the
  mean wind, downwind), v (horizontal, to the left of u) and w (up). With ``h`` in feet, clamped to
  [10, 1000] ft,

      L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
      σ_w = turbulence_intensity_m_s (= 0.1 W20 in the standard),  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4,

  and the shaping filters (frozen turbulence, time scale ``T = L / V``, V = airspeed)

      H_u(s) = σ_u sqrt(2 L_u / (π V)) / (1 + T_u s),
      H_{v,w}(s) = σ sqrt(L / (π V)) (1 + √3 T s) / (1 + T s)².

  Each filter is a unit-variance state-space process in the dimensionless time ``τ = t / T`` that is
  discretised *exactly* over each tick (closed-form transition and process-noise covariance), so the
  stationary statistics are exact for any tick and any (slowly varying) ``T``: correlation
  ``e^{-ξ/L}`` for u and ``(1 - ξ/(2L)) e^{-ξ/L}`` for v, w (ξ = V τ T, the distance flown);
* discrete gust: ``w_gust = A/2 (1 - cos(2π (t - t_g) / d))`` for ``t_g <= t <= t_g + d`` (peak ``A`` at
  ``t_g + d/2``), ``A`` given in n.

Randomness: the generator given to the model draws the initial turbulence state (5 normals: u, v1, v2, w1,
w2) at construction and 5 normals in the same order on every :meth:`WindModel.step` after the first.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.vehicle.config import WindConfig

__all__ = [
    "FT_M",
    "MIN_AIRSPEED_M_S",
    "DRYDEN_MIN_ALTITUDE_M",
    "DRYDEN_MAX_ALTITUDE_M",
    "steady_wind_n",
    "dryden_scales",
    "gust_n",
    "WindModel",
]

FT_M = 0.3048
"""One foot in metres."""

MIN_AIRSPEED_M_S = 1.0
"""Floor on the airspeed that sets the turbulence time scale ``T = L / V`` (frozen turbulence fails at V -> 0)."""

DRYDEN_MIN_ALTITUDE_M = 10.0 * FT_M
"""Lower end of the validity of the low-altitude Dryden model (10 ft); lower altitudes use this value."""

DRYDEN_MAX_ALTITUDE_M = 1000.0 * FT_M
"""Upper end of the low-altitude Dryden model (1000 ft); higher altitudes use this value."""


def steady_wind_n(
    speed_m_s: float, from_direction_rad: float, reference_height_m: float, shear_exponent: float, altitude_m: float
) -> np.ndarray:
    """Steady wind with power-law shear, n frame (ENU).

    Parameters
    ----------
    speed_m_s : float
        Wind speed at the reference height, m/s.
    from_direction_rad : float
        Direction the wind blows FROM, rad, clockwise from north (+y).
    reference_height_m : float
        Height at which ``speed_m_s`` applies, m.
    shear_exponent : float
        Power-law exponent α (0: uniform profile).
    altitude_m : float
        Height above the pad (ground), m.

    Returns
    -------
    np.ndarray, shape (3,)
        Air velocity, m/s, ENU; zero at and below the ground when α > 0.
    """
    if altitude_m <= 0.0 and shear_exponent > 0.0:
        return np.zeros(3)
    speed = (
        speed_m_s * (max(altitude_m, 0.0) / reference_height_m) ** shear_exponent if shear_exponent > 0.0 else speed_m_s
    )
    return -speed * np.array([math.sin(from_direction_rad), math.cos(from_direction_rad), 0.0])


def dryden_scales(altitude_m: float, sigma_w_m_s: float) -> tuple[float, float, float, float]:
    """Low-altitude Dryden length scales and intensities (MIL-F-8785C, MIL-HDBK-1797).

    Parameters
    ----------
    altitude_m : float
        Height above ground, m; clamped to [10, 1000] ft.
    sigma_w_m_s : float
        Vertical turbulence intensity σ_w, m/s (0.1 × the wind speed at 20 ft in the standard).

    Returns
    -------
    L_u_m, L_w_m, sigma_u_m_s, sigma_w_m_s : float
        Longitudinal/lateral length scale ``L_u = L_v`` (m), vertical length scale ``L_w`` (m), horizontal
        intensity ``σ_u = σ_v`` (m/s) and the vertical intensity σ_w (m/s).
    """
    h_ft = min(max(altitude_m, DRYDEN_MIN_ALTITUDE_M), DRYDEN_MAX_ALTITUDE_M) / FT_M
    d = 0.177 + 0.000823 * h_ft
    l_u = h_ft / d**1.2 * FT_M
    l_w = h_ft * FT_M
    return l_u, l_w, sigma_w_m_s / d**0.4, sigma_w_m_s


def gust_n(t_s: float, start_s: float, duration_s: float, amplitude_n: np.ndarray) -> np.ndarray:
    """1-cosine discrete gust, m/s in n: ``A/2 (1 - cos(2π (t - t_g)/d))`` on ``[t_g, t_g + d]``, else 0."""
    if start_s < 0.0 or t_s < start_s or t_s > start_s + duration_s:
        return np.zeros(3)
    return 0.5 * (1.0 - math.cos(2.0 * math.pi * (t_s - start_s) / duration_s)) * np.asarray(amplitude_n, dtype=float)


@njit(cache=True)
def _series_in(n, h):
    """``∫_0^h σ^n e^{-2σ} dσ`` by its power series (h <= 0.5; 30 terms reach machine precision)."""
    total = 0.0
    term = h ** (n + 1)  # (-2)^k h^(n+k+1) / k!
    for k in range(30):
        total += term / (n + k + 1)
        term *= -2.0 * h / (k + 1)
    return total


@njit(cache=True)
def _second_order_step(h):
    """Exact discretisation over dimensionless step ``h`` of ``x1' = x2, x2' = -x1 - 2 x2 + η``,
    ``E[η η] = 4 δ`` (stationary covariance I). Returns ``Φ`` (2x2) and the Cholesky factor of ``Q_d``."""
    e = math.exp(-h)
    phi = np.empty((2, 2))
    phi[0, 0] = e * (1.0 + h)
    phi[0, 1] = e * h
    phi[1, 0] = -e * h
    phi[1, 1] = e * (1.0 - h)
    # Q_d = 4 ∫_0^h e^{-2σ} [σ², σ(1-σ); σ(1-σ), (1-σ)²] dσ
    if h <= 0.5:
        i0 = _series_in(0, h)
        i1 = _series_in(1, h)
        i2 = _series_in(2, h)
    else:
        e2 = math.exp(-2.0 * h)
        i0 = 0.5 * (1.0 - e2)
        i1 = 0.25 * (1.0 - e2 * (1.0 + 2.0 * h))
        i2 = 0.25 * (1.0 - e2 * (1.0 + 2.0 * h + 2.0 * h * h))
    q11 = 4.0 * i2
    q12 = 4.0 * (i1 - i2)
    q22 = 4.0 * (i0 - 2.0 * i1 + i2)
    chol = np.zeros((2, 2))
    l11 = math.sqrt(max(q11, 0.0))
    chol[0, 0] = l11
    if l11 > 0.0:
        chol[1, 0] = q12 / l11
    chol[1, 1] = math.sqrt(max(q22 - chol[1, 0] ** 2, 0.0))
    return phi, chol


@njit(cache=True)
def _dryden_advance(x, noise5, h_u, h_w):
    """Advance the unit-variance Dryden state ``x = [u, v1, v2, w1, w2]`` in place.

    ``h_u = dt V / L_u`` (u and v), ``h_w = dt V / L_w`` (w)."""
    a = math.exp(-h_u)
    x[0] = a * x[0] + math.sqrt(-math.expm1(-2.0 * h_u)) * noise5[0]
    for base in (1, 3):
        h = h_u if base == 1 else h_w
        phi, chol = _second_order_step(h)
        x1 = phi[0, 0] * x[base] + phi[0, 1] * x[base + 1] + chol[0, 0] * noise5[base]
        x2 = phi[1, 0] * x[base] + phi[1, 1] * x[base + 1] + chol[1, 0] * noise5[base] + chol[1, 1] * noise5[base + 1]
        x[base] = x1
        x[base + 1] = x2


_SQRT3 = math.sqrt(3.0)


class WindModel:
    """Air velocity in n: steady power-law wind + Dryden turbulence + optional 1-cosine gust.

    Parameters
    ----------
    cfg : WindConfig
        Steady wind, turbulence and gust parameters.
    rng : np.random.Generator
        This model's own generator (turbulence white noise).
    dt_s : float
        Time between consecutive :meth:`step` calls (the lockstep tick), s.

    Attributes
    ----------
    turbulence_axes_n : np.ndarray, shape (3, 3)
        Columns: the u (downwind), v (left of downwind) and w (up) turbulence axes in n.
    last_turbulence_n : np.ndarray, shape (3,)
        Turbulence part of the last returned wind, m/s, n frame (for analysis).

    Notes
    -----
    The k-th call of :meth:`step` (k = 0, 1, ...) returns the turbulence state of instant ``k·dt``; the
    state is advanced from the previous call's over ``dt`` with the time scale ``L(h) / V`` of the current
    arguments. The initial state is drawn from the stationary distribution, so the turbulence is
    statistically stationary from the first tick.
    """

    def __init__(self, cfg: WindConfig, rng: np.random.Generator, dt_s: float):
        if dt_s <= 0.0:
            raise ValueError("dt_s must be positive")
        self.cfg = cfg
        self.dt_s = float(dt_s)
        self._rng = rng
        self.turbulence_on = cfg.turbulence == "dryden" and cfg.turbulence_intensity_m_s > 0.0
        psi = cfg.from_direction_rad
        # turbulence axes in n: u downwind, v = z x u (left of downwind), w up
        u_axis = -np.array([math.sin(psi), math.cos(psi), 0.0])
        v_axis = np.array([-u_axis[1], u_axis[0], 0.0])
        self.turbulence_axes_n = np.column_stack([u_axis, v_axis, np.array([0.0, 0.0, 1.0])])
        self._gust_amplitude_n = np.asarray(cfg.gust_amplitude_m_s, dtype=np.float64)
        self._x = rng.standard_normal(5) if self.turbulence_on else np.zeros(5)
        self._calls = 0
        self.last_turbulence_n = np.zeros(3)

    def turbulence_unit(self) -> np.ndarray:
        """Current unit-variance turbulence outputs ``[u, v, w]`` (dimensionless), before scaling by σ(h)."""
        x = self._x
        return np.array([x[0], 0.5 * (x[1] + _SQRT3 * x[2]), 0.5 * (x[3] + _SQRT3 * x[4])])

    def step(self, t_s: float, altitude_m: float, airspeed_m_s: float) -> np.ndarray:
        """Air velocity for this tick (the plant holds it over the tick).

        Parameters
        ----------
        t_s : float
            Sim time of the tick, s (used by the gust).
        altitude_m : float
            Height of the vehicle above the pad (ground), m.
        airspeed_m_s : float
            Current airspeed ``|v - wind|``, m/s; sets the turbulence time scale (floored at
            :data:`MIN_AIRSPEED_M_S`).

        Returns
        -------
        np.ndarray, shape (3,)
            Velocity of the air, m/s, n frame (ENU).
        """
        cfg = self.cfg
        wind = steady_wind_n(
            cfg.speed_m_s, cfg.from_direction_rad, cfg.reference_height_m, cfg.shear_exponent, altitude_m
        )
        if self.turbulence_on:
            l_u, l_w, sig_u, sig_w = dryden_scales(altitude_m, cfg.turbulence_intensity_m_s)
            if self._calls > 0:
                v = max(float(airspeed_m_s), MIN_AIRSPEED_M_S)
                _dryden_advance(self._x, self._rng.standard_normal(5), self.dt_s * v / l_u, self.dt_s * v / l_w)
            y = self.turbulence_unit()
            turb = self.turbulence_axes_n @ (y * np.array([sig_u, sig_u, sig_w]))
            self.last_turbulence_n = turb
            wind = wind + turb
        self._calls += 1
        if cfg.gust_start_s >= 0.0:
            wind = wind + gust_n(t_s, cfg.gust_start_s, cfg.gust_duration_s, self._gust_amplitude_n)
        return wind
