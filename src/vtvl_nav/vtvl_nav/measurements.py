"""Measurement models and IMU process noise shared by the navigation filters (ROS-free).

Public API (small and stable; the RIEKF and the EKF baseline both use it):

Barometer, eq. 86 (``z`` = height of the sensor above the pad, n-frame up, m):

* :func:`baro_pressure` ``(z_m, pad_altitude_m, p0_pa, t0_k) -> p_pa``: ``h(z) = p_ISA(h_pad + z)``
  (:func:`vtvl_common.atmosphere.isa_pressure`, the same function as the plant's barometer model);
* :func:`baro_dpdz` ``(z_m, pad_altitude_m, p0_pa, t0_k) -> dp/dz`` (Pa/m): the analytic derivative,
  the hydrostatic ``-p g0 / (R T)`` (valid in both ISA layers);
* :func:`baro_height` ``(p_pa, pad_altitude_m, p0_pa, t0_k) -> z_m``: the exact inverse of
  :func:`baro_pressure` (used to initialise the height from the barometer during alignment).

  The measurement Jacobian of the barometer with respect to the position error ``δp`` is the row
  ``[0, 0, dp/dz]``; with respect to every other error coordinate it is zero.

GNSS (and the pad pseudo-measurements): position and velocity are observed directly,
``h_p(x) = p_n``, ``h_v(x) = v_n``; their Jacobians with respect to ``δp`` / ``δv`` are identities
(:data:`H_POS`, :data:`H_VEL`, 3x15 in the common error coordinates :data:`vtvl_nav.interface.ERR`).

Rangefinder (slant range to the flat ground z = 0 along a body-fixed beam ``d`` from a sensor at ``r`` from
the centre of mass, :func:`vtvl_common.ranging.slant_range`):

* :func:`range_model` ``(p_n, q_nb, lever_b, beam_b) -> (ρ, H)``: ``ρ = N / c`` with the sensor's height
  ``N = p_z + e_zᵀ R r`` and the beam's cosine ``c = -e_zᵀ R d``. With the n-frame attitude error
  ``R_true = Exp(δθ) R``, ``δ(e_zᵀ R a) = δθᵀ (R a × e_z)``, so ``∂ρ/∂δp = [0, 0, 1/c]`` and
  ``∂ρ/∂δθ = (R r × e_z)/c + N (R d × e_z)/c²``; the other columns are zero.

IMU process noise (white noise per sample -> continuous PSD -> discrete covariance over the TRUE dt):

* :func:`white_noise_psd` ``(std_per_sample, rate_hz) -> psd``: a sample of std ``σ`` taken every
  ``Δt = 1/rate`` is the average of continuous white noise of PSD ``N = σ² Δt`` over that period, so
  ``N`` (units ``(x)² s``, e.g. (rad/s)² s = rad²/s) is rate independent;
* :func:`imu_noise_variances` ``(dt_s, imu_cfg) -> (var_dtheta, var_dv, var_dbg, var_dba)``: per-axis
  variances of the increments over an interval ``dt``: angle random walk ``N_g dt`` (rad²), velocity
  random walk ``N_a dt`` ((m/s)²), bias random walks ``σ_walk² dt``. At the nominal rate
  ``N_g dt = σ_g² Δt²``, the variance of one sample's angle increment; over a gap of length ``dt`` the
  noise is integrated over the real ``dt``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.atmosphere import (
    G0_M_S2,
    H_TROPOPAUSE_M,
    LAPSE_TROPOSPHERE_K_M,
    R_AIR_J_KG_K,
    isa_pressure,
    isa_temperature,
)
from vtvl_common.ranging import range_kernel

__all__ = [
    "baro_pressure",
    "baro_dpdz",
    "baro_height",
    "H_POS",
    "H_VEL",
    "range_model",
    "white_noise_psd",
    "imu_noise_psd4",
    "imu_noise_variances",
]

_EXP_TROPO = -G0_M_S2 / (R_AIR_J_KG_K * LAPSE_TROPOSPHERE_K_M)

H_POS = np.hstack([np.eye(3), np.zeros((3, 12))])
"""Jacobian of ``h_p(x) = p_n`` w.r.t. the common error state (3x15)."""
H_POS.flags.writeable = False

H_VEL = np.hstack([np.zeros((3, 3)), np.eye(3), np.zeros((3, 9))])
"""Jacobian of ``h_v(x) = v_n`` w.r.t. the common error state (3x15)."""
H_VEL.flags.writeable = False


@njit(cache=True)
def baro_pressure(z_m: float, pad_altitude_m: float, p0_pa: float, t0_k: float) -> float:
    """Barometer measurement model, eq. 86 (noise-free).

    Parameters
    ----------
    z_m : float
        Height of the sensor above the pad, m (n-frame z, up).
    pad_altitude_m : float
        Altitude of the pad above sea level, m.
    p0_pa, t0_k : float
        ISA sea-level pressure (Pa) and temperature (K).

    Returns
    -------
    float
        Static pressure, Pa.
    """
    return isa_pressure(pad_altitude_m + z_m, p0_pa, t0_k)


@njit(cache=True)
def baro_dpdz(z_m: float, pad_altitude_m: float, p0_pa: float, t0_k: float) -> float:
    """Analytic derivative ``dh/dz`` of :func:`baro_pressure`, Pa/m.

    Differentiating eq. 86, ``p = p0 (T/T0)^E`` with ``T = T0 + L h`` and ``E = -g0/(R L)``, gives
    ``dp/dh = p E L / T = -p g0 / (R T)`` (the hydrostatic equation ``dp/dh = -ρ g0``); in the isothermal
    layer ``p ∝ exp(-g0 h/(R T11))`` gives the same expression with ``T = T11``.

    Parameters
    ----------
    z_m, pad_altitude_m, p0_pa, t0_k : float
        As :func:`baro_pressure`.

    Returns
    -------
    float
        ``dp/dz``, Pa/m (negative; about -12 Pa/m at sea level).
    """
    h = pad_altitude_m + z_m
    return -isa_pressure(h, p0_pa, t0_k) * G0_M_S2 / (R_AIR_J_KG_K * isa_temperature(h, t0_k))


@njit(cache=True)
def baro_height(p_pa: float, pad_altitude_m: float, p0_pa: float, t0_k: float) -> float:
    """Inverse of :func:`baro_pressure`: height above the pad, m, at which the ISA pressure is ``p_pa``.

    Parameters
    ----------
    p_pa : float
        Static pressure, Pa (> 0).
    pad_altitude_m, p0_pa, t0_k : float
        As :func:`baro_pressure`.

    Returns
    -------
    float
        Height above the pad, m.
    """
    t11 = t0_k + LAPSE_TROPOSPHERE_K_M * H_TROPOPAUSE_M
    p11 = p0_pa * (t11 / t0_k) ** _EXP_TROPO
    if p_pa > p11:
        h = (t0_k / LAPSE_TROPOSPHERE_K_M) * ((p_pa / p0_pa) ** (1.0 / _EXP_TROPO) - 1.0)
    else:
        h = H_TROPOPAUSE_M - R_AIR_J_KG_K * t11 / G0_M_S2 * math.log(p_pa / p11)
    return h - pad_altitude_m


def range_model(p_n: np.ndarray, q_nb: np.ndarray, lever_b: np.ndarray, beam_b: np.ndarray) -> tuple[float, np.ndarray]:
    """Rangefinder measurement model and its Jacobian in the common error coordinates (module docstring).

    Parameters
    ----------
    p_n : np.ndarray, shape (3,)
        Estimated CG position, m, n.
    q_nb : np.ndarray, shape (4,)
        Estimated attitude, body -> n.
    lever_b : np.ndarray, shape (3,)
        Sensor position relative to the CG, m, body.
    beam_b : np.ndarray, shape (3,)
        Unit beam direction, body.

    Returns
    -------
    range_m : float
        Predicted slant range, m (``inf`` when the beam does not point down).
    H : np.ndarray, shape (1, 15)
        ``∂ρ/∂δx`` (zero when the beam does not point down).
    """
    f = np.ascontiguousarray
    rho, _c, dz, dth = range_kernel(
        f(p_n, dtype=np.float64), f(q_nb, dtype=np.float64), f(lever_b, dtype=np.float64), f(beam_b, dtype=np.float64)
    )
    H = np.zeros((1, 15))
    H[0, 2] = dz
    H[0, 6:9] = dth
    return float(rho), H


def white_noise_psd(std_per_sample: float, rate_hz: float) -> float:
    """Continuous white-noise PSD equivalent to a per-sample noise std at a sample rate.

    Parameters
    ----------
    std_per_sample : float
        Standard deviation of the white noise of one sample (e.g. rad/s or m/s²).
    rate_hz : float
        Sample rate, Hz.

    Returns
    -------
    float
        ``σ² / rate`` (e.g. (rad/s)² s), the two-sided PSD whose average over one sample period has
        std ``σ``.
    """
    return float(std_per_sample) ** 2 / float(rate_hz)


def imu_noise_psd4(imu_cfg) -> np.ndarray:
    """``[N_g, N_a, σ_bg_walk², σ_ba_walk²]``: the continuous noise densities of the IMU model
    (:func:`white_noise_psd` of the white noises, the squared bias random walks), as the cores' kernels take them."""
    return np.array(
        [
            white_noise_psd(imu_cfg.gyro_noise_std_rad_s, imu_cfg.rate_hz),
            white_noise_psd(imu_cfg.accel_noise_std_m_s2, imu_cfg.rate_hz),
            imu_cfg.gyro_bias_walk_rad_s_sqrt_s**2,
            imu_cfg.accel_bias_walk_m_s2_sqrt_s**2,
        ]
    )


def imu_noise_variances(dt_s: float, imu_cfg) -> tuple[float, float, float, float]:
    """Per-axis variances of the IMU noise increments over an interval of length ``dt_s``.

    Parameters
    ----------
    dt_s : float
        True interval between two IMU samples, s.
    imu_cfg : vtvl_nav.config.NavImuConfig
        Rate, per-sample noise stds and bias random-walk densities.

    Returns
    -------
    var_dtheta : float
        Angle random walk over ``dt``, rad² (``N_g dt``).
    var_dv : float
        Velocity random walk over ``dt``, (m/s)² (``N_a dt``).
    var_dbg : float
        Gyro bias random walk over ``dt``, (rad/s)².
    var_dba : float
        Accelerometer bias random walk over ``dt``, (m/s²)².
    """
    n_g = white_noise_psd(imu_cfg.gyro_noise_std_rad_s, imu_cfg.rate_hz)
    n_a = white_noise_psd(imu_cfg.accel_noise_std_m_s2, imu_cfg.rate_hz)
    return (
        n_g * dt_s,
        n_a * dt_s,
        imu_cfg.gyro_bias_walk_rad_s_sqrt_s**2 * dt_s,
        imu_cfg.accel_bias_walk_m_s2_sqrt_s**2 * dt_s,
    )
