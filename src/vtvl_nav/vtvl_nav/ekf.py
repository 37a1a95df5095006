"""Quaternion EKF, the baseline of paper §6.3 (eqs. 74-87): the attitude quaternion itself is a state.

State (16, :data:`IX`): ``x = [p^n (3), v^n (3), q^{nb} (4), b_a^b (3), b_g^b (3)]`` — position (m) and
velocity (m/s) in n (ENU at the pad), the attitude body -> n as a Hamilton quaternion ``[w, x, y, z]``,
accelerometer bias (m/s², body) and gyro bias (rad/s, body). The IMU samples are the *inputs* of the
process model (the paper's eq. 87 lists gyro and accelerometer as measurements as well; using them as both
is inconsistent, so here they only drive the prediction); barometer (eq. 86) and GNSS position/velocity are
the measurements. See ``docs/navigation.md`` ("Quaternion EKF baseline") for the derivation of every Jacobian below.

Process model ``x_{k+1} = f(x_k, u_k)`` (Euler discretisation of the Fourth Model §4.4, eq. 74/80), with
``q̄ = q / |q|`` (``f`` depends on the direction of ``q`` only), ``R = R(q̄)``:

* ``ω = ω_m - b_g - R^T ω_ie^n``          body rate w.r.t. n, earth-rate compensated (eqs. 83-84)
* ``q+ = n(q̄ ⊗ exp(ω dt / 2))`` with ``n(r) = r / |r|`` (§6.3's norm-preserving update, then normalised
  against round-off)
* ``a^n = R(q_m) (a_m - b_a) + g^n``, ``g^n = [0, 0, -g0]``, ``q_m = q̄ ⊗ exp(ω dt / 4)`` (eq. 85 solved
  for the acceleration; the Navigator passes the mean of the samples at both ends of the step, which
  belongs to the middle of the step, so it is rotated with the mid-step attitude ``R(q̄) Exp(ω dt / 2)`` —
  the same second-order discretisation as the RIEKF, :func:`vtvl_nav.riekf.predict_kernel`)
* ``p+ = p + v dt + a^n dt²/2``, ``v+ = v + a^n dt``
* ``b_a+ = b_a``, ``b_g+ = b_g`` (random walks in the process noise).

Normalisation and the covariance: every quaternion row of ``F = ∂f/∂x`` contains the normalisation
Jacobian ``(I - q̂ q̂^T)/|r|`` and every quaternion column the Jacobian of ``q̄ = q/|q|``, so the
propagated covariance has no variance along the quaternion's norm direction and no correlation of it with
anything (it is not a physical degree of freedom). To keep the 16x16 covariance positive definite the
filter then puts a fixed small variance :data:`NORM_STD` ² along ``q̂`` (also after each update, where the
quaternion is renormalised with the same Jacobian, and in :meth:`QuaternionEKF.initialize`). No
measurement depends on ``q`` along ``q̂`` and no ``F`` column does, so this bookkeeping variance never
reaches another state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.earth import G0_M_S2, earth_rate_n
from vtvl_common.quaternion import log_rotvec, mul
from vtvl_common.ranging import BEAM_DOWN_B

from .config import NavConfig
from .interface import ERR, UpdateResult
from .measurements import baro_dpdz, baro_pressure, imu_noise_variances, range_model

__all__ = [
    "IX",
    "NX",
    "NORM_STD",
    "QuaternionEKF",
    "process_model",
    "dtheta_dq",
    "common_map",
    "common_map_inverse",
    "attitude_error",
]

NX = 16
"""Dimension of the EKF state."""

NORM_STD = 1e-6
"""Standard deviation kept along the quaternion's norm direction ``q̂`` (dimensionless)."""


class _StateLayout:
    """Named slices of the 16-dim EKF state."""

    P = slice(0, 3)
    V = slice(3, 6)
    Q = slice(6, 10)
    BA = slice(10, 13)
    BG = slice(13, 16)
    N = NX


IX = _StateLayout()


# ---------------------------------------------------------------------------------------------- kernels
@njit(cache=True, inline="always")
def _qleft(q):
    """``L(q)`` with ``q ⊗ p = L(q) p``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    m = np.empty((4, 4))
    m[0, 0], m[0, 1], m[0, 2], m[0, 3] = w, -x, -y, -z
    m[1, 0], m[1, 1], m[1, 2], m[1, 3] = x, w, -z, y
    m[2, 0], m[2, 1], m[2, 2], m[2, 3] = y, z, w, -x
    m[3, 0], m[3, 1], m[3, 2], m[3, 3] = z, -y, x, w
    return m


@njit(cache=True, inline="always")
def _qright(p):
    """``M(p)`` with ``q ⊗ p = M(p) q``."""
    w, x, y, z = p[0], p[1], p[2], p[3]
    m = np.empty((4, 4))
    m[0, 0], m[0, 1], m[0, 2], m[0, 3] = w, -x, -y, -z
    m[1, 0], m[1, 1], m[1, 2], m[1, 3] = x, w, z, -y
    m[2, 0], m[2, 1], m[2, 2], m[2, 3] = y, -z, w, x
    m[3, 0], m[3, 1], m[3, 2], m[3, 3] = z, y, -x, w
    return m


@njit(cache=True, inline="always")
def _rotmat(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    r = np.empty((3, 3))
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - w * z)
    r[0, 2] = 2.0 * (x * z + w * y)
    r[1, 0] = 2.0 * (x * y + w * z)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - w * x)
    r[2, 0] = 2.0 * (x * z - w * y)
    r[2, 1] = 2.0 * (y * z + w * x)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return r


@njit(cache=True, inline="always")
def _skew(a):
    m = np.zeros((3, 3))
    m[0, 1], m[0, 2] = -a[2], a[1]
    m[1, 0], m[1, 2] = a[2], -a[0]
    m[2, 0], m[2, 1] = -a[1], a[0]
    return m


@njit(cache=True)
def _drot(q, a, transpose):
    """Derivative (3x4) of ``R(q) a`` (or ``R(q)^T a``) w.r.t. the four quaternion components, with ``R``
    the quadratic form of :func:`vtvl_common.quaternion.to_rotmat` (``R a = a + 2w u×a + 2u×(u×a)``)."""
    w = q[0]
    u = q[1:4]
    s = -1.0 if transpose else 1.0
    d = np.empty((3, 4))
    ua = u[0] * a[0] + u[1] * a[1] + u[2] * a[2]
    cu = np.cross(u, a)
    sk = _skew(a)
    for i in range(3):
        d[i, 0] = 2.0 * s * cu[i]
        for j in range(3):
            d[i, 1 + j] = -2.0 * s * w * sk[i, j] + 2.0 * (u[i] * a[j] - 2.0 * a[i] * u[j])
        d[i, 1 + i] += 2.0 * ua
    return d


@njit(cache=True)
def _exp_half_and_jac(phi):
    """``e = exp(φ/2) = [cos(a/2), φ sin(a/2)/a]`` (``a = |φ|``) and ``∂e/∂φ`` (4x3), series near 0."""
    a2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    a = math.sqrt(a2)
    if a < 1e-4:
        k = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0  # sin(a/2)/a
        dk_over_a = -1.0 / 24.0 + a2 / 960.0  # k'(a)/a
        c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0
    else:
        k = math.sin(0.5 * a) / a
        c = math.cos(0.5 * a)
        dk_over_a = (0.5 * c * a - math.sin(0.5 * a)) / (a2 * a)
    e = np.empty(4)
    e[0] = c
    de = np.empty((4, 3))
    for i in range(3):
        e[1 + i] = k * phi[i]
        de[0, i] = -0.5 * k * phi[i]  # d cos(a/2)/dφ = -sin(a/2)/(2a) φ
        for j in range(3):
            de[1 + i, j] = dk_over_a * phi[i] * phi[j]
        de[1 + i, i] += k
    return e, de


@njit(cache=True)
def _propagate(x, dt, gyro, accel, earth_n, g):
    """One Euler step ``f(x, u)`` with ``F = ∂f/∂x`` (16x16) and ``B = ∂f/∂u`` (16x6, ``u = [ω_m, a_m]``)."""
    q = x[6:10]
    s = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    qb = q / s
    nq = (np.eye(4) - np.outer(qb, qb)) / s  # ∂q̄/∂q
    ba = x[10:13]
    bg = x[13:16]
    r = _rotmat(qb)
    fb = accel - ba
    omega = gyro - bg - r.T @ earth_n
    e, de = _exp_half_and_jac(omega * dt)
    rq = _qleft(qb) @ e  # q̄ ⊗ e
    sr = math.sqrt(rq[0] * rq[0] + rq[1] * rq[1] + rq[2] * rq[2] + rq[3] * rq[3])
    qn = rq / sr
    nr = (np.eye(4) - np.outer(qn, qn)) / sr  # ∂n(r)/∂r
    # the (trapezoid-mean) specific force belongs to the middle of the step: rotate it with the mid-step
    # attitude q_m = q̄ ⊗ exp(ω dt/4) (unit by construction: a product of unit quaternions)
    em, dem = _exp_half_and_jac(omega * (0.5 * dt))
    qm = _qleft(qb) @ em
    rn = _rotmat(qm)
    a_n = rn @ fb
    a_n[2] -= g

    xn = x.copy()
    for i in range(3):
        xn[i] = x[i] + x[3 + i] * dt + 0.5 * a_n[i] * dt * dt
        xn[3 + i] = x[3 + i] + a_n[i] * dt
    xn[6:10] = qn

    F = np.eye(16)
    B = np.zeros((16, 6))
    dw_dq = -(_drot(qb, earth_n, True) @ nq)  # ∂ω/∂q
    dr_dw = (_qleft(qb) @ de) * dt  # ∂r/∂ω
    dr_dq = _qright(e) @ nq + dr_dw @ dw_dq
    dqn_dq = nr @ dr_dq  # ∂q+/∂q
    dqn_dw = nr @ dr_dw  # ∂q+/∂ω = ∂q+/∂ω_m = -∂q+/∂b_g
    dm_dw = (_qleft(qb) @ dem) * (0.5 * dt)  # ∂q_m/∂ω
    dm_dq = _qright(em) @ nq + dm_dw @ dw_dq  # ∂q_m/∂q
    dR = _drot(qm, fb, False)  # ∂(R(q_m) f)/∂q_m
    da_dq = dR @ dm_dq  # ∂a^n/∂q
    da_dw = dR @ dm_dw  # ∂a^n/∂ω
    for i in range(3):
        F[i, 3 + i] = dt
        for j in range(4):
            F[i, 6 + j] = 0.5 * dt * dt * da_dq[i, j]
            F[3 + i, 6 + j] = dt * da_dq[i, j]
        for j in range(3):
            F[i, 10 + j] = -0.5 * dt * dt * rn[i, j]
            F[3 + i, 10 + j] = -dt * rn[i, j]
            F[i, 13 + j] = -0.5 * dt * dt * da_dw[i, j]
            F[3 + i, 13 + j] = -dt * da_dw[i, j]
            B[i, 3 + j] = 0.5 * dt * dt * rn[i, j]
            B[3 + i, 3 + j] = dt * rn[i, j]
            B[i, j] = 0.5 * dt * dt * da_dw[i, j]
            B[3 + i, j] = dt * da_dw[i, j]
    for i in range(4):
        for j in range(4):
            F[6 + i, 6 + j] = dqn_dq[i, j]
        for j in range(3):
            F[6 + i, 13 + j] = -dqn_dw[i, j]
            B[6 + i, j] = dqn_dw[i, j]
    return xn, F, B, omega


@njit(cache=True)
def _predict_kernel(x, P, dt, gyro, accel, earth_n, g, var_dtheta, var_dv, var_dba, var_dbg, norm_var):
    """``x <- f(x, u)``, ``P <- F P F^T + Q`` (eq. 67) with ``Q = G diag(var) G^T`` + bias walks, then the
    norm-direction variance. ``G = B / dt`` maps angle/velocity increments (rad, m/s) to the state."""
    xn, F, B, omega = _propagate(x, dt, gyro, accel, earth_n, g)
    Pn = F @ P @ F.T
    inv_dt2 = 1.0 / (dt * dt)
    for i in range(16):
        for j in range(16):
            acc = 0.0
            for k in range(3):
                acc += B[i, k] * B[j, k] * var_dtheta + B[i, 3 + k] * B[j, 3 + k] * var_dv
            Pn[i, j] += acc * inv_dt2
    for i in range(3):
        Pn[10 + i, 10 + i] += var_dba
        Pn[13 + i, 13 + i] += var_dbg
    qn = xn[6:10]
    for i in range(4):
        for j in range(4):
            Pn[6 + i, 6 + j] += norm_var * qn[i] * qn[j]
    Pn = 0.5 * (Pn + Pn.T)
    return xn, Pn, omega


@njit(cache=True)
def _renormalise(x, P, norm_var):
    """Normalise the quaternion state and map ``P`` with the normalisation Jacobian ``(I - q̂q̂^T)/|q|``,
    then reset the variance along ``q̂`` to ``norm_var``."""
    q = x[6:10]
    s = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    qh = q / s
    T = np.eye(16)
    T[6:10, 6:10] = (np.eye(4) - np.outer(qh, qh)) / s
    Pn = T @ P @ T.T
    for i in range(4):
        for j in range(4):
            Pn[6 + i, 6 + j] += norm_var * qh[i] * qh[j]
    x[6:10] = qh
    return 0.5 * (Pn + Pn.T)


@njit(cache=True)
def _update_kernel(x, P, y, H, R, gate, norm_var):
    """Gated EKF update (eqs. 68, 81) with the Joseph form (eq. 73). Returns ``(x, P, nis, accepted)``."""
    S = H @ P @ H.T + R
    S = 0.5 * (S + S.T)
    Sinv_y = np.linalg.solve(S, y)
    nis = float(y @ Sinv_y)
    if not (nis <= gate):  # also rejects NaN
        return x, P, nis, False
    K = np.linalg.solve(S, H @ P).T  # P H^T S^-1 (S, P symmetric)
    xn = x + K @ y
    A = np.eye(16) - K @ H
    Pn = A @ P @ A.T + K @ R @ K.T
    Pn = _renormalise(xn, Pn, norm_var)
    return xn, Pn, nis, True


# ---------------------------------------------------------------------------------------------- maps
def process_model(x: np.ndarray, dt_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray, earth_n: np.ndarray):
    """The process model ``f`` and its Jacobians (for tests and tools).

    Parameters
    ----------
    x : np.ndarray, shape (16,)
        EKF state (layout :data:`IX`); the quaternion need not be unit (``f`` uses its direction).
    dt_s : float
        Step, s.
    gyro_rad_s, accel_m_s2 : np.ndarray, shape (3,)
        IMU sample: angular rate w.r.t. inertial space (rad/s) and specific force (m/s²), body axes.
    earth_n : np.ndarray, shape (3,)
        Earth rate in n, rad/s (eq. 84).

    Returns
    -------
    x_next : np.ndarray (16,)
    F : np.ndarray (16, 16)
        ``∂f/∂x`` (eq. 78).
    B : np.ndarray (16, 6)
        ``∂f/∂[ω_m, a_m]``.
    omega_b : np.ndarray (3,)
        Compensated body rate w.r.t. n used in the step, rad/s.
    """
    return _propagate(
        np.asarray(x, dtype=np.float64),
        float(dt_s),
        np.ascontiguousarray(gyro_rad_s, dtype=np.float64),
        np.ascontiguousarray(accel_m_s2, dtype=np.float64),
        np.asarray(earth_n, dtype=np.float64),
        G0_M_S2,
    )


def dtheta_dq(q_nb: np.ndarray) -> np.ndarray:
    """Jacobian (3x4) of the n-frame attitude error ``δθ = log(q_true ⊗ q^{-1})`` w.r.t. ``q_true`` at
    ``q_true = q`` (unit ``q``).

    With ``q_true = q + δq``, ``q_true ⊗ q* = [1, 0] + δq ⊗ q*`` and ``δθ ≈ 2 vec(δq ⊗ q*)``, so
    ``J = 2 [0 I3] M(q*)`` (``M(p)`` the right-multiplication matrix):
    ``J = 2 [[-x, w, -z, y], [-y, z, w, -x], [-z, -y, x, w]]``. ``J q = 0`` (a change of norm is no
    rotation) and ``J J^T = 4 I3``, so ``J^+ = J^T / 4``.
    """
    w, x, y, z = (float(c) for c in q_nb)
    return 2.0 * np.array([[-x, w, -z, y], [-y, z, w, -x], [-z, -y, x, w]])


def common_map(q_nb: np.ndarray) -> np.ndarray:
    """``T`` (15x16): common error coordinates :data:`ERR` from EKF state perturbations,
    ``blockdiag(I6, J(q), I6)`` with ``J`` from :func:`dtheta_dq`."""
    T = np.zeros((ERR.N, NX))
    T[0:6, 0:6] = np.eye(6)
    T[ERR.TH, IX.Q] = dtheta_dq(q_nb)
    T[9:15, 10:16] = np.eye(6)
    return T


def common_map_inverse(q_nb: np.ndarray) -> np.ndarray:
    """``T^+`` (16x15): the right inverse ``blockdiag(I6, J^T/4, I6)`` of :func:`common_map`
    (``T T^+ = I15``; ``T^+`` maps a rotation ``δθ`` to the tangent perturbation ``δq = ½ [0, δθ] ⊗ q``)."""
    Ti = np.zeros((NX, ERR.N))
    Ti[0:6, 0:6] = np.eye(6)
    Ti[IX.Q, ERR.TH] = dtheta_dq(q_nb).T / 4.0
    Ti[10:16, 9:15] = np.eye(6)
    return Ti


# ---------------------------------------------------------------------------------------------- filter
class QuaternionEKF:
    """The §6.3 EKF with the quaternion as four states (implements :class:`vtvl_nav.interface.FilterCore`).

    Parameters
    ----------
    cfg : NavConfig
        Uses ``cfg.imu`` (per-sample noise, rate, bias walks -> process noise) and ``cfg.site`` (latitude
        for the earth rate, pad altitude and ISA reference for the barometer).

    Attributes
    ----------
    x : np.ndarray (16,)
        State (layout :data:`IX`).
    P : np.ndarray (16, 16)
        Covariance of ``x``.
    omega_b : np.ndarray (3,)
        Bias- and earth-rate-compensated body rate w.r.t. n of the latest IMU sample, rad/s.
    """

    name = "ekf"

    def __init__(self, cfg: NavConfig | None = None):
        self.cfg = cfg if cfg is not None else NavConfig()
        site = self.cfg.site
        self._earth_n = earth_rate_n(site.latitude_rad)
        self._baro_ref = (
            float(site.pad_altitude_m),
            float(site.sea_level_pressure_pa),
            float(site.sea_level_temperature_k),
        )
        self._norm_var = NORM_STD**2
        self.x = np.zeros(NX)
        self.x[6] = 1.0
        self.P = np.eye(NX)
        self.omega_b = np.zeros(3)
        self._H_pos = np.zeros((3, NX))
        self._H_pos[:, IX.P] = np.eye(3)
        self._H_vel = np.zeros((3, NX))
        self._H_vel[:, IX.V] = np.eye(3)

    # ------------------------------------------------------------------ FilterCore
    def initialize(self, p_n, v_n, q_nb, accel_bias_b, gyro_bias_b, P_common) -> None:
        """Set the state and its covariance given in the common error coordinates :data:`ERR`.

        ``P = T^+ P_common T^+^T + σ_n² q̂ q̂^T`` (:func:`common_map_inverse`, :data:`NORM_STD`), so that
        :meth:`covariance_common` returns ``P_common`` exactly.
        """
        q = np.asarray(q_nb, dtype=np.float64)
        q = q / np.linalg.norm(q)
        self.x = np.concatenate(
            [
                np.asarray(p_n, float),
                np.asarray(v_n, float),
                q,
                np.asarray(accel_bias_b, float),
                np.asarray(gyro_bias_b, float),
            ]
        )
        Pc = np.asarray(P_common, dtype=np.float64)
        Ti = common_map_inverse(q)
        P = Ti @ Pc @ Ti.T
        P[IX.Q, IX.Q] += self._norm_var * np.outer(q, q)
        self.P = 0.5 * (P + P.T)

    def predict(self, dt_s: float, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray) -> None:
        """Strapdown step over the true ``dt_s`` with one IMU sample (eqs. 80, 67; earth rate eqs. 83-84).

        Parameters
        ----------
        dt_s : float
            Time since the previous sample, s (a gap is integrated over its true length); ``<= 0`` is a no-op.
        gyro_rad_s : np.ndarray (3,)
            Measured rate w.r.t. inertial space, rad/s, body axes.
        accel_m_s2 : np.ndarray (3,)
            Measured specific force, m/s², body axes.
        """
        dt = float(dt_s)
        if not dt > 0.0:
            return
        vth, vdv, vbg, vba = imu_noise_variances(dt, self.cfg.imu)
        self.x, self.P, self.omega_b = _predict_kernel(
            self.x,
            self.P,
            dt,
            np.ascontiguousarray(gyro_rad_s, dtype=np.float64),
            np.ascontiguousarray(accel_m_s2, dtype=np.float64),
            self._earth_n,
            G0_M_S2,
            vth,
            vdv,
            vba,
            vbg,
            self._norm_var,
        )

    def _update(self, y, H, R, gate) -> UpdateResult:
        """Gated Joseph-form update; a non-finite measurement or covariance is rejected (NIS = NaN)."""
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(R))):
            return UpdateResult(float("nan"), False)
        x, P, nis, ok = _update_kernel(self.x, self.P, y, H, R, float(gate), self._norm_var)
        if ok:
            self.x, self.P = x, P
        return UpdateResult(nis, bool(ok))

    def update_baro(self, pressure_pa: float, variance_pa2: float, gate_chi2: float) -> UpdateResult:
        """Barometer update, eq. 86: ``h(x) = p_ISA(h_pad + z)``, ``H = [0, 0, dp/dz, 0, ...]`` (Joseph form).

        Parameters
        ----------
        pressure_pa : float
            Measured static pressure, Pa.
        variance_pa2 : float
            Its noise variance, Pa².
        gate_chi2 : float
            Reject when the normalised innovation squared exceeds this (1 dof).
        """
        h, H = self.baro_model(self.x)
        y = np.array([float(pressure_pa) - h])
        return self._update(y, H, np.array([[float(variance_pa2)]]), gate_chi2)

    def baro_model(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Eq. 86 at state ``x``: ``h(x) = p_ISA(h_pad + p_z)`` (Pa) and its Jacobian ``∂h/∂x`` (1x16),
        ``dp/dz = -p g0 / (R T)`` in column ``p_z`` (:mod:`vtvl_nav.measurements`)."""
        z = float(x[2])
        H = np.zeros((1, NX))
        H[0, 2] = baro_dpdz(z, *self._baro_ref)
        return float(baro_pressure(z, *self._baro_ref)), H

    def update_range(self, range_m: float, variance_m2: float, lever_b: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Rangefinder update: ``h(x) = ρ(p, q)`` (:func:`~vtvl_nav.measurements.range_model`), its Jacobian
        taken to this filter's state through the common coordinates, ``H = H_common T`` (:func:`common_map`)."""
        q = self.x[IX.Q] / np.linalg.norm(self.x[IX.Q])
        rho, Hc = range_model(self.x[IX.P], q, lever_b, BEAM_DOWN_B)
        if not math.isfinite(rho):
            return UpdateResult(float("nan"), False)
        y = np.array([float(range_m) - rho])
        return self._update(y, Hc @ common_map(q), np.array([[float(variance_m2)]]), gate_chi2)

    def update_position(self, p_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Position update ``h(x) = p^n``, ``H = [I3, 0]`` (GNSS, or the pad position); ``cov`` in m²."""
        y = np.ascontiguousarray(p_n, dtype=np.float64) - self.x[IX.P]
        return self._update(y, self._H_pos, np.ascontiguousarray(cov, dtype=np.float64), gate_chi2)

    def update_velocity(self, v_n: np.ndarray, cov: np.ndarray, gate_chi2: float) -> UpdateResult:
        """Velocity update ``h(x) = v^n``, ``H = [0, I3, 0]`` (GNSS, or zero velocity); ``cov`` in (m/s)²."""
        y = np.ascontiguousarray(v_n, dtype=np.float64) - self.x[IX.V]
        return self._update(y, self._H_vel, np.ascontiguousarray(cov, dtype=np.float64), gate_chi2)

    def state(self):
        """``(p_n, v_n, q_nb, accel_bias_b, gyro_bias_b)`` (copies; ``q_nb`` unit)."""
        x = self.x
        return x[IX.P].copy(), x[IX.V].copy(), x[IX.Q].copy(), x[IX.BA].copy(), x[IX.BG].copy()

    def covariance_common(self) -> np.ndarray:
        """15x15 covariance in :data:`ERR`: ``T P T^T`` with ``T = blockdiag(I6, J(q), I6)``
        (:func:`common_map`; ``J`` = ∂δθ/∂q of :func:`dtheta_dq`)."""
        T = common_map(self.x[IX.Q])
        Pc = T @ self.P @ T.T
        return 0.5 * (Pc + Pc.T)


def attitude_error(q_true: np.ndarray, q_est: np.ndarray) -> np.ndarray:
    """``δθ = log(q_true ⊗ q_est^{-1})``, rad, n frame (the evaluation convention)."""
    qe = np.asarray(q_est, dtype=np.float64)
    return log_rotvec(mul(np.asarray(q_true, dtype=np.float64), np.array([qe[0], -qe[1], -qe[2], -qe[3]])))
