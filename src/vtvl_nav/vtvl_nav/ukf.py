"""Unscented Kalman filter baseline on filterpy (USQUE-like attitude), a :class:`FilterCore` (ROS-free).

The paper's future work (§6) and the issue-8 baseline. The sigma-point machinery is filterpy's
(:class:`filterpy.kalman.MerweScaledSigmaPoints`, :class:`filterpy.kalman.UnscentedKalmanFilter`); what a
rotation needs is supplied around it, after Crassidis & Markley's USQUE (2003):

* filterpy's state is 15 numbers in the common error coordinates :data:`ERR` — ``[p, v, δθ, b_a, b_g]`` — where
  ``δθ`` is the n-frame rotation vector of the attitude relative to a *reference* quaternion ``q_ref`` kept by this
  class (``q = exp(δθ/2) ⊗ q_ref``). The mean's ``δθ`` is folded into ``q_ref`` after every step (and the
  covariance reset with :func:`vtvl_nav.riekf.reset_jacobian`), so the vector stays small where a Euclidean mean
  and difference of rotation vectors are accurate, and ``P`` is the covariance in the common coordinates.
* **Prediction**: each sigma point is flown through the common strapdown (:func:`vtvl_nav.riekf._strapdown`) with
  its own biases and attitude; its new attitude is expressed against the reference flown with the mean's biases.
  A sigma point's rotation vector is kept continuous across the ``|δθ| = π`` branch cut (2π unwrapping), which a
  large heading spread crosses. Process noise is added after the transform (filterpy's additive ``Q``), the
  same discrete IMU noise as the RIEKF's.
* **Updates**: barometer, rangefinder, position and velocity, each a function of the sigma point (no Jacobian);
  filterpy's update (``P − K S Kᵀ``), the χ² gate on ``yᵀ S⁻¹ y`` applied by undoing a rejected update.
  filterpy's ``update`` reuses the sigma points of the last ``predict``; several updates at one instant
  (baro, range and GNSS in one tick) need them redrawn from the current mean and covariance first, which this
  class does (filterpy cannot express it through its arguments — the one place it is worked around).
* Sigma points: ``α = 0.5, β = 2, κ = 0`` — spread ``√(n + λ) = 1.94 σ``, so a 90° heading standard deviation
  keeps its sigma points inside ±π (with ``α = 1`` they would sit at ±3.9 σ and wrap).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter
from numba import njit

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.quaternion import exp_rotvec, log_rotvec, mul, normalize
from vtvl_common.ranging import BEAM_DOWN_B, range_kernel

from .config import NavConfig
from .interface import ERR, UpdateResult
from .measurements import baro_pressure, imu_noise_psd4
from .riekf import _strapdown, reset_jacobian

__all__ = ["UKF", "sigma_step", "unwrap_rotvec"]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def unwrap_rotvec(r: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The rotation vector equivalent to ``r`` (``r + 2πk r/|r|``) nearest to ``ref``."""
    n = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    if n < 1e-12:
        return r.copy()
    u = r / n
    best = r.copy()
    dbest = np.sum((r - ref) ** 2)
    for k in (-2, -1, 1, 2):
        c = r + (_TWO_PI * k) * u
        d = np.sum((c - ref) ** 2)
        if d < dbest:
            best, dbest = c, d
    return best


@njit(cache=True)
def _conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


@njit(cache=True)
def sigma_step(s, dt, gyro, accel, earth_n, g, q_ref, q_next):
    """One sigma point (15, common coordinates against ``q_ref``) through the strapdown; the result against
    ``q_next`` (the reference flown with the mean's biases)."""
    x = np.empty(16)
    x[0:6] = s[0:6]
    x[6:10] = normalize(mul(exp_rotvec(s[6:9]), q_ref))
    x[10:16] = s[9:15]
    _strapdown(x, dt, gyro, accel, earth_n, g)
    out = np.empty(15)
    out[0:6] = x[0:6]
    out[6:9] = unwrap_rotvec(log_rotvec(mul(x[6:10], _conj(q_next))), s[6:9])
    out[9:15] = x[10:16]
    return out


def _fx(s, dt, gyro, accel, earth_n, g, q_ref, q_next):
    """filterpy's ``fx(x, dt, **fx_args)``: a plain function (deep-copied by reference with the filter)."""
    return sigma_step(s, dt, gyro, accel, earth_n, g, q_ref, q_next)


@njit(cache=True)
def _attitude(s, q_ref):
    return normalize(mul(exp_rotvec(s[6:9]), q_ref))


def _sqrt(P: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor (filterpy's convention: rows are the sigma offsets); a covariance that lost positive
    definiteness to round-off is repaired by clipping its eigenvalues (a non-PSD ``P`` would otherwise end the
    flight with LinAlgError)."""
    try:
        return scipy.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        w, V = np.linalg.eigh(0.5 * (P + P.T))
        w = np.maximum(w, 1e-18)
        return (V * np.sqrt(w)).T


class UKF:
    """Unscented Kalman filter on filterpy with a USQUE-like attitude (module docstring), a :class:`FilterCore`.

    Parameters
    ----------
    cfg : NavConfig
        IMU noise model and site (as :class:`vtvl_nav.riekf.RIEKF`).
    """

    name = "ukf"
    ALPHA, BETA, KAPPA = 0.5, 2.0, 0.0

    def __init__(self, cfg: NavConfig):
        self.cfg = cfg
        imu = cfg.imu
        self._ng, self._na, self._wg, self._wa = (float(v) for v in imu_noise_psd4(imu))
        self._earth_n = earth_rate_n(cfg.site.latitude_rad)
        self._g = G0_M_S2
        s = cfg.site
        self._baro_ref = (float(s.pad_altitude_m), float(s.sea_level_pressure_pa), float(s.sea_level_temperature_k))
        self.points = MerweScaledSigmaPoints(ERR.N, self.ALPHA, self.BETA, self.KAPPA, sqrt_method=_sqrt)
        self.ukf = UnscentedKalmanFilter(
            dim_x=ERR.N, dim_z=1, dt=1.0 / imu.rate_hz, hx=None, fx=_fx, points=self.points
        )
        self.q_ref = np.array([1.0, 0.0, 0.0, 0.0])

    # --- helpers ------------------------------------------------------------------------------------------
    def _process_noise(self, dt: float) -> np.ndarray:
        Q = np.zeros((ERR.N, ERR.N))
        na, I3 = self._na, np.eye(3)
        Q[0:3, 0:3] = na * dt**3 / 3.0 * I3
        Q[0:3, 3:6] = Q[3:6, 0:3] = 0.5 * na * dt**2 * I3
        Q[3:6, 3:6] = na * dt * I3
        Q[6:9, 6:9] = self._ng * dt * I3
        Q[9:12, 9:12] = self._wa * dt * I3
        Q[12:15, 12:15] = self._wg * dt * I3
        return Q

    def _fold(self) -> None:
        """Move the mean's rotation vector into the reference and reset the covariance (module docstring)."""
        u = self.ukf
        d = u.x[6:9].copy()
        if np.any(d != 0.0):
            self.q_ref = normalize(mul(exp_rotvec(d), self.q_ref))
            u.x[6:9] = 0.0
            G = reset_jacobian(d)
            u.P = G @ u.P @ G.T
        u.P = 0.5 * (u.P + u.P.T)

    def _update(self, z: np.ndarray, R: np.ndarray, hx, gate_chi2: float) -> UpdateResult:
        u = self.ukf
        x0, P0 = u.x.copy(), u.P.copy()
        u.sigmas_f = self.points.sigma_points(u.x, u.P)  # redrawn: several updates may share one instant
        u.update(z, R=R, hx=hx)
        y = np.atleast_1d(u.y)
        nis = float(y @ u.SI @ y)
        if not (nis <= gate_chi2):  # also rejects NaN
            u.x, u.P = x0, P0
            return UpdateResult(nis, False)
        self._fold()
        return UpdateResult(nis, True)

    # --- FilterCore -------------------------------------------------------------------------------------
    def initialize(self, p_n, v_n, q_nb, accel_bias_b, gyro_bias_b, P_common) -> None:
        """Set the mean (``δθ = 0`` against ``q_ref = q_nb``) and the covariance (common coordinates)."""
        x = np.zeros(ERR.N)
        x[ERR.P], x[ERR.V], x[ERR.BA], x[ERR.BG] = p_n, v_n, accel_bias_b, gyro_bias_b
        self.ukf.x = x
        P = np.array(P_common, dtype=np.float64)
        self.ukf.P = 0.5 * (P + P.T)
        self.q_ref = normalize(np.asarray(q_nb, dtype=np.float64))

    def predict(self, dt_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray) -> None:
        """The sigma points through the strapdown (unscented transform) plus the IMU noise over ``dt_s``."""
        u, dt = self.ukf, float(dt_s)
        gyro = np.ascontiguousarray(gyro_rad_s, dtype=np.float64)
        accel = np.ascontiguousarray(accel_m_s2, dtype=np.float64)
        ref = np.empty(16)
        ref[0:6], ref[6:10], ref[10:16] = u.x[0:6], self.q_ref, u.x[9:15]
        _strapdown(ref, dt, gyro, accel, self._earth_n, self._g)
        q_next = ref[6:10].copy()
        u.Q = self._process_noise(dt)
        u.predict(dt=dt, gyro=gyro, accel=accel, earth_n=self._earth_n, g=self._g, q_ref=self.q_ref, q_next=q_next)
        self.q_ref = q_next
        self._fold()

    def update_baro(self, pressure_pa: float, variance_pa2: float, gate_chi2: float) -> UpdateResult:
        """Barometer, eq. 86, through the sigma points."""
        ref = self._baro_ref

        def hx(s):
            return np.array([baro_pressure(s[2], *ref)])

        return self._update(np.array([float(pressure_pa)]), np.array([[float(variance_pa2)]]), hx, float(gate_chi2))

    def update_range(self, range_m: float, variance_m2: float, lever_b: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Rangefinder through the sigma points; skipped when a sigma point's beam does not reach the ground."""
        lever = np.ascontiguousarray(lever_b, dtype=np.float64)
        q_ref = self.q_ref

        def hx(s):
            return np.array([range_kernel(np.ascontiguousarray(s[0:3]), _attitude(s, q_ref), lever, BEAM_DOWN_B)[0]])

        for s in self.points.sigma_points(self.ukf.x, self.ukf.P):
            if not math.isfinite(hx(s)[0]):
                return UpdateResult(math.nan, False)
        return self._update(np.array([float(range_m)]), np.array([[float(variance_m2)]]), hx, float(gate_chi2))

    def update_position(self, p_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Position (GNSS, pad)."""
        return self._update(
            np.asarray(p_n, dtype=np.float64), np.asarray(cov, dtype=np.float64), lambda s: s[0:3], float(gate_chi2)
        )

    def update_velocity(self, v_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Velocity (GNSS, zero velocity on the pad)."""
        return self._update(
            np.asarray(v_n, dtype=np.float64), np.asarray(cov, dtype=np.float64), lambda s: s[3:6], float(gate_chi2)
        )

    def state(self):
        """``(p_n, v_n, q_nb, accel_bias_b, gyro_bias_b)`` (copies)."""
        x = self.ukf.x
        q = normalize(mul(exp_rotvec(np.ascontiguousarray(x[6:9])), self.q_ref))
        return x[0:3].copy(), x[3:6].copy(), q, x[9:12].copy(), x[12:15].copy()

    def covariance_common(self) -> np.ndarray:
        """``P`` (its coordinates are the common ones)."""
        return self.ukf.P.copy()
