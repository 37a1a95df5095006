"""Error-state ("right-invariant") extended Kalman filter after the paper's §6.4 (ROS-free).

Nominal state ``x = [p^n (3), v^n (3), q^{nb} (4), b_a^b (3), b_g^b (3)]`` (16 floats, :data:`XI`), error state
``δx = [δp, δv, δθ, δb_a, δb_g]`` (15, eq. 89 without its angular-velocity row) in exactly the common error
coordinates :data:`vtvl_nav.interface.ERR`:

    p_true = p + δp,  v_true = v + δv,  q_true = exp(δθ/2) ⊗ q  (δθ in the n frame),  b_true = b + δb.

The IMU drives the prediction (inputs, never measurements); barometer, GNSS and the pad pseudo-measurements
correct it. Everything numeric lives in three numba kernels (:func:`predict_kernel`, :func:`update_kernel`,
and the helpers they share) so one predict costs a few microseconds. See docs/navigation.md ("RIEKF") for
the derivation of F, G and H and the deviations from the paper.

Module-level helpers used by the tests and the evaluation: :func:`inject` (eq. 91, ``x ⊕ δx``),
:func:`state_error` (``x_true ⊖ x``), :func:`left_jacobian` (``J_l`` of SO(3)), :func:`reset_jacobian`
(``G`` of eqs. 92-94), :func:`error_jacobian` (the discrete ``F`` of one strapdown step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.quaternion import exp_rotvec, log_rotvec, mul, normalize, skew, to_rotmat
from vtvl_common.ranging import BEAM_DOWN_B

from .config import NavConfig
from .interface import ERR, UpdateResult
from .measurements import H_POS, H_VEL, baro_dpdz, baro_pressure, imu_noise_psd4, range_model

__all__ = [
    "RIEKF",
    "KernelCore",
    "XI",
    "inject",
    "state_error",
    "left_jacobian",
    "reset_jacobian",
    "error_jacobian",
    "predict_kernel",
    "update_kernel",
]


class _NominalLayout:
    """Slices of the 16-float nominal state vector."""

    P = slice(0, 3)
    V = slice(3, 6)
    Q = slice(6, 10)
    BA = slice(10, 13)
    BG = slice(13, 16)
    N = 16


XI = _NominalLayout()


@njit(cache=True)
def left_jacobian(phi: np.ndarray) -> np.ndarray:
    """Left Jacobian of SO(3): ``Exp(φ + ε) = Exp(J_l(φ) ε) Exp(φ)`` to first order in ``ε``.

    ``J_l(φ) = I + (1 - cos a)/a² [φ]× + (a - sin a)/a³ [φ]×²`` with ``a = |φ|`` (series below 1e-4 rad).
    """
    a2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    a = math.sqrt(a2)
    S = skew(phi)
    if a < 1e-4:
        c1 = 0.5 - a2 / 24.0
        c2 = 1.0 / 6.0 - a2 / 120.0
    else:
        c1 = (1.0 - math.cos(a)) / a2
        c2 = (a - math.sin(a)) / (a2 * a)
    return np.eye(3) + c1 * S + c2 * (S @ S)


@njit(cache=True)
def _inject(x: np.ndarray, dx: np.ndarray) -> None:
    """In place ``x ← x ⊕ δx`` (eq. 91): additive p, v, biases; ``q ← exp(δθ/2) ⊗ q`` (n-frame error)."""
    for i in range(6):
        x[i] += dx[i]
    q = normalize(mul(exp_rotvec(dx[6:9]), x[6:10]))
    x[6:10] = q
    for i in range(6):
        x[10 + i] += dx[9 + i]


def inject(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """``x ⊕ δx`` (eq. 91) as a new array.

    Parameters
    ----------
    x : np.ndarray, shape (16,)
        Nominal state (:data:`XI` layout).
    dx : np.ndarray, shape (15,)
        Error state in the common coordinates :data:`ERR`.
    """
    out = np.array(x, dtype=np.float64)
    _inject(out, np.asarray(dx, dtype=np.float64))
    return out


def state_error(x_true: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x_true ⊖ x``: the error ``δx`` (common coordinates) with ``x_true = x ⊕ δx``.

    ``δθ = log(q_true ⊗ q^{-1})`` (n frame); the rest are differences.
    """
    x_true = np.asarray(x_true, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    dx = np.empty(15)
    dx[0:6] = x_true[0:6] - x[0:6]
    qe = mul(x_true[6:10], np.array([x[6], -x[7], -x[8], -x[9]]))
    dx[6:9] = log_rotvec(qe)
    dx[9:15] = x_true[10:16] - x[10:16]
    return dx


@njit(cache=True)
def _strapdown(x, dt, gyro, accel, earth_n, g):
    """Nominal strapdown over ``dt`` with the interval's IMU reading (in place).

    ``ω = ω_m - b_g - Rᵀ ω_ie`` (eqs. 83-84), ``f = a_m - b_a`` (eq. 85); the specific force is rotated
    with the mid-interval attitude ``R_mid = R Exp(ω dt/2)`` (second order), ``a = R_mid f + g^n``;
    ``p += v dt + a dt²/2``, ``v += a dt``, ``q ← q ⊗ exp(ω dt/2)`` (§6.3, unit norm kept).
    Returns ``(R, R_mid, f, ω)``.
    """
    q = x[6:10]
    R = to_rotmat(q)
    w = gyro - x[13:16] - R.T @ earth_n  # compensated rate of b relative to n (eqs. 83-84), body
    f = accel - x[10:13]  # compensated specific force (eq. 85), body
    Rm = to_rotmat(mul(q, exp_rotvec(0.5 * dt * w)))
    a = Rm @ f
    a[2] -= g
    for i in range(3):
        x[i] += x[3 + i] * dt + 0.5 * a[i] * dt * dt
        x[3 + i] += a[i] * dt
    x[6:10] = normalize(mul(q, exp_rotvec(w * dt)))  # q ⊗ exp(ω dt / 2), §6.3
    return R, Rm, f, w


@njit(cache=True)
def _error_jacobian(R, Rm, f, w, dt, earth_n):
    """Discrete error-state transition ``F`` of one strapdown step (see :func:`error_jacobian`)."""
    F = np.eye(15)
    Se = skew(earth_n)
    # acceleration error δa = Aθ δθ + Aba δb_a + Abg δb_g
    B = Rm @ skew(f) @ left_jacobian(0.5 * dt * w).T * (0.5 * dt)  # Rm [f]x J_r(ω dt/2) dt/2
    Ath = -skew(Rm @ f) + B @ R.T @ Se
    Abg = B
    M = R @ left_jacobian(w * dt) * dt
    Tth = M @ R.T @ Se
    h2 = 0.5 * dt * dt
    for i in range(3):
        F[i, 3 + i] = dt
        for j in range(3):
            F[i, 6 + j] = Ath[i, j] * h2
            F[i, 9 + j] = -Rm[i, j] * h2
            F[i, 12 + j] = Abg[i, j] * h2
            F[3 + i, 6 + j] = Ath[i, j] * dt
            F[3 + i, 9 + j] = -Rm[i, j] * dt
            F[3 + i, 12 + j] = Abg[i, j] * dt
            F[6 + i, 6 + j] -= Tth[i, j]
            F[6 + i, 12 + j] = -M[i, j]
    return F


@njit(cache=True)
def predict_kernel(x, P, dt, gyro, accel, earth_n, g, psd4):
    """One prediction step in place: strapdown of ``x`` and ``P ← F P Fᵀ + Q``.

    Parameters
    ----------
    x : np.ndarray, shape (16,)
        Nominal state (modified).
    P : np.ndarray, shape (15, 15)
        Error covariance (modified).
    dt : float
        True interval, s.
    gyro, accel : np.ndarray, shape (3,)
        IMU sample (rad/s, m/s², body).
    earth_n : np.ndarray, shape (3,)
        Earth rate, rad/s, n frame.
    g : float
        Gravity, m/s².
    psd4 : np.ndarray, shape (4,)
        ``[N_g, N_a, σ_bg_walk², σ_ba_walk²]`` continuous noise densities.

    Returns
    -------
    np.ndarray, shape (3,)
        Compensated body rate ``ω_b`` of this sample, rad/s.
    """
    R, Rm, f, w = _strapdown(x, dt, gyro, accel, earth_n, g)
    F = _error_jacobian(R, Rm, f, w, dt, earth_n)
    Pn = F @ P @ F.T
    na = psd4[1]
    for i in range(3):
        Pn[i, i] += na * dt * dt * dt / 3.0
        Pn[i, 3 + i] += 0.5 * na * dt * dt
        Pn[3 + i, i] += 0.5 * na * dt * dt
        Pn[3 + i, 3 + i] += na * dt
        Pn[6 + i, 6 + i] += psd4[0] * dt
        Pn[9 + i, 9 + i] += psd4[3] * dt
        Pn[12 + i, 12 + i] += psd4[2] * dt
    for i in range(15):
        for j in range(i, 15):
            s = 0.5 * (Pn[i, j] + Pn[j, i])
            P[i, j] = s
            P[j, i] = s
    return w


@njit(cache=True)
def _reset_jacobian(dtheta):
    G = np.eye(15)
    G[6:9, 6:9] = left_jacobian(dtheta)
    return G


@njit(cache=True)
def update_kernel(x, P, y, H, Rm, gate):
    """Joseph-form update (eq. 73), injection (eq. 91) and reset (eqs. 92-94), in place.

    Parameters
    ----------
    x : np.ndarray, shape (16,)
        Nominal state (modified when accepted).
    P : np.ndarray, shape (15, 15)
        Error covariance (modified when accepted).
    y : np.ndarray, shape (m,)
        Innovation ``z - h(x)``.
    H : np.ndarray, shape (m, 15)
        Measurement Jacobian w.r.t. the error state.
    Rm : np.ndarray, shape (m, m)
        Measurement noise covariance.
    gate : float
        χ² gate on the NIS (``inf``: no gate).

    Returns
    -------
    nis : float
        ``yᵀ S⁻¹ y``.
    accepted : bool
        Whether the update was applied (``nis <= gate``).
    """
    PHt = P @ H.T
    S = H @ PHt + Rm
    Sinv = np.linalg.inv(S)
    Sy = Sinv @ y
    nis = 0.0
    for i in range(y.shape[0]):
        nis += y[i] * Sy[i]
    if not (nis <= gate):  # also rejects NaN
        return nis, False
    K = PHt @ Sinv
    dx = K @ y
    IKH = np.eye(15) - K @ H
    Pn = IKH @ P @ IKH.T + K @ Rm @ K.T
    _inject(x, dx)
    G = _reset_jacobian(dx[6:9])
    Pn = G @ Pn @ G.T
    for i in range(15):
        for j in range(i, 15):
            s = 0.5 * (Pn[i, j] + Pn[j, i])
            P[i, j] = s
            P[j, i] = s
    return nis, True


def reset_jacobian(dtheta_hat: np.ndarray) -> np.ndarray:
    """Reset Jacobian ``G`` (eqs. 92-94) for an injected attitude correction ``δθ̂`` (n frame).

    After ``q⁺ = exp(δθ̂/2) ⊗ q`` the error w.r.t. ``q⁺`` is ``δθ⁺ = log(exp(δθ/2) ⊗ exp(-δθ̂/2))``; its
    derivative at ``δθ = δθ̂`` is ``J_l(δθ̂) ≈ I + [δθ̂/2]×`` (the *plus* sign is that of an n-frame
    error; a body-frame error ``q ⊗ exp(δθ/2)`` would give ``I - [δθ̂/2]×``). All other blocks are ``I``.
    """
    return _reset_jacobian(np.asarray(dtheta_hat, dtype=np.float64))


def error_jacobian(x: np.ndarray, dt: float, gyro: np.ndarray, accel: np.ndarray, earth_n: np.ndarray) -> np.ndarray:
    """The discrete error-state Jacobian ``F`` of one strapdown step from nominal ``x`` (eq. 89, corrected).

    With ``R = R(q)``, ``f = a_m - b_a``, ``ω = ω_m - b_g - Rᵀ ω_ie``, ``R_mid = R Exp(ω dt/2)``,
    ``J = J_l(ω dt)``, ``B = R_mid [f]× J_r(ω dt/2) dt/2`` and the acceleration error
    ``δa = (-[R_mid f]× + B Rᵀ [ω_ie]×) δθ - R_mid δb_a + B δb_g``::

        δp' = δp + δv dt + δa dt²/2
        δv' = δv + δa dt
        δθ' = (I - R J Rᵀ [ω_ie]× dt) δθ - R J dt δb_g
        δb' = δb

    Parameters
    ----------
    x : np.ndarray, shape (16,)
        Nominal state before the step.
    dt : float
        Step, s.
    gyro, accel : np.ndarray, shape (3,)
        IMU reading of the interval (rad/s, m/s², body).
    earth_n : np.ndarray, shape (3,)
        Earth rate, rad/s, n frame.
    """
    y = np.array(x, dtype=np.float64)
    R, Rm, f, w = _strapdown(
        y,
        float(dt),
        np.asarray(gyro, dtype=np.float64),
        np.asarray(accel, dtype=np.float64),
        np.asarray(earth_n, dtype=np.float64),
        G0_M_S2,
    )
    return _error_jacobian(R, Rm, f, w, float(dt), np.asarray(earth_n, dtype=np.float64))


class KernelCore:
    """What the two numba-kernel cores share (:class:`RIEKF` here, :class:`vtvl_nav.inekf.InEKF`): the 16-float
    nominal state of :data:`XI` flown by the common strapdown, and the measurement models of
    :mod:`vtvl_nav.measurements` with their Jacobians in the common coordinates :data:`ERR`. A subclass names its two
    kernels (``_predict``: strapdown and covariance propagation; ``_update``: gate, Joseph update, injection and reset,
    taking the common-coordinate ``H``) and its ``initialize`` / ``covariance_common``.

    Parameters
    ----------
    cfg : NavConfig
        IMU noise model (``cfg.imu``), site (``cfg.site``: ISA reference for eq. 86, latitude for the earth rate).
    """

    name = "kernel"
    _predict = staticmethod(predict_kernel)
    _update = staticmethod(update_kernel)

    def __init__(self, cfg: NavConfig):
        self.cfg = cfg
        self._psd4 = imu_noise_psd4(cfg.imu)
        self._earth_n = earth_rate_n(cfg.site.latitude_rad)
        self._g = G0_M_S2
        s = cfg.site
        self._baro_ref = (float(s.pad_altitude_m), float(s.sea_level_pressure_pa), float(s.sea_level_temperature_k))
        self.x = np.zeros(XI.N)
        self.x[6] = 1.0
        self.P = np.eye(ERR.N)
        self._H_baro = np.zeros((1, ERR.N))
        self._y1 = np.zeros(1)
        self._R1 = np.zeros((1, 1))

    def _set_state(self, p_n, v_n, q_nb, accel_bias_b, gyro_bias_b) -> None:
        self.x[XI.P] = p_n
        self.x[XI.V] = v_n
        self.x[XI.Q] = normalize(np.asarray(q_nb, dtype=np.float64))
        self.x[XI.BA] = accel_bias_b
        self.x[XI.BG] = gyro_bias_b

    def predict(self, dt_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray) -> None:
        """Strapdown and covariance propagation over the true ``dt_s`` with one IMU sample (eqs. 83-85)."""
        self._predict(
            self.x,
            self.P,
            float(dt_s),
            np.ascontiguousarray(gyro_rad_s, dtype=np.float64),
            np.ascontiguousarray(accel_m_s2, dtype=np.float64),
            self._earth_n,
            self._g,
            self._psd4,
        )

    def update_baro(self, pressure_pa: float, variance_pa2: float, gate_chi2: float) -> UpdateResult:
        """Barometer update, eq. 86: ``y = p_m - h(p_z)``, ``H = [0 0 dh/dz | 0 ...]``."""
        z = self.x[2]
        self._y1[0] = pressure_pa - baro_pressure(z, *self._baro_ref)
        self._H_baro[0, 2] = baro_dpdz(z, *self._baro_ref)
        self._R1[0, 0] = variance_pa2
        nis, ok = self._update(self.x, self.P, self._y1, self._H_baro, self._R1, float(gate_chi2))
        return UpdateResult(float(nis), bool(ok))

    def update_range(self, range_m: float, variance_m2: float, lever_b: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Rangefinder update: ``y = ρ_m - ρ(p, q)``, ``H = ∂ρ/∂δx`` (:func:`~vtvl_nav.measurements.range_model`;
        the beam is the body's -z axis, the sensor ``lever_b`` m from the CG in body axes)."""
        rho, H = range_model(self.x[XI.P], self.x[XI.Q], lever_b, BEAM_DOWN_B)
        if not math.isfinite(rho):
            return UpdateResult(math.nan, False)
        self._y1[0] = float(range_m) - rho
        self._R1[0, 0] = variance_m2
        nis, ok = self._update(self.x, self.P, self._y1, H, self._R1, float(gate_chi2))
        return UpdateResult(float(nis), bool(ok))

    def update_position(self, p_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Position update ``h(x) = p`` (GNSS, pad position)."""
        y = np.ascontiguousarray(p_n, dtype=np.float64) - self.x[XI.P]
        c = np.ascontiguousarray(cov, dtype=np.float64)
        nis, ok = self._update(self.x, self.P, y, H_POS, c, float(gate_chi2))
        return UpdateResult(float(nis), bool(ok))

    def update_velocity(self, v_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Velocity update ``h(x) = v`` (GNSS, zero velocity on the pad)."""
        y = np.ascontiguousarray(v_n, dtype=np.float64) - self.x[XI.V]
        c = np.ascontiguousarray(cov, dtype=np.float64)
        nis, ok = self._update(self.x, self.P, y, H_VEL, c, float(gate_chi2))
        return UpdateResult(float(nis), bool(ok))

    def state(self):
        """``(p_n, v_n, q_nb, accel_bias_b, gyro_bias_b)`` (copies)."""
        x = self.x
        return x[XI.P].copy(), x[XI.V].copy(), x[XI.Q].copy(), x[XI.BA].copy(), x[XI.BG].copy()


class RIEKF(KernelCore):
    """Error-state EKF with the attitude error in the navigation frame (paper §6.4), a :class:`FilterCore`.

    Parameters
    ----------
    cfg : NavConfig
        IMU noise model (``cfg.imu``), site (``cfg.site``: ISA reference for eq. 86, latitude for the earth
        rate).
    """

    name = "riekf"
    _predict = staticmethod(predict_kernel)
    _update = staticmethod(update_kernel)

    # --- FilterCore -------------------------------------------------------------------------------------
    def initialize(self, p_n, v_n, q_nb, accel_bias_b, gyro_bias_b, P_common) -> None:
        """Set the nominal state and the covariance (common coordinates = this filter's error coordinates)."""
        self._set_state(p_n, v_n, q_nb, accel_bias_b, gyro_bias_b)
        P = np.array(P_common, dtype=np.float64)
        self.P = 0.5 * (P + P.T)

    def covariance_common(self) -> np.ndarray:
        """The error covariance (its coordinates are the common ones, :data:`ERR`)."""
        return self.P.copy()
