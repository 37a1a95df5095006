"""Right-invariant EKF on SE₂(3) with appended biases (the "imperfect" InEKF), a :class:`FilterCore` (ROS-free).

After Barrau & Bonnabel (2017) and Hartley et al. (2020). The IMU extended pose ``X = (R, v, p)`` lives on SE₂(3)
(:mod:`vtvl_nav.se23`); the error is right-invariant, ``η = X̂ X⁻¹ = exp(ξ)``, ``ξ = (ξ_R, ξ_v, ξ_p)``, with the
bias errors additive, ``b = b̂ + δb``. The covariance ``P`` (15×15) is that of ``(ξ_R, ξ_v, ξ_p, δb_a, δb_g)``.

* **Mean**: the same strapdown as the paper's filter (:func:`vtvl_nav.riekf.predict_kernel`'s nominal step), so
  the four cores differ only in what they believe about their error.
* **Covariance**: ``Φ = exp(A dt)`` (series to third order) of the right-invariant error dynamics ``A``
  (:func:`vtvl_nav.se23.error_dynamics`, without the Coriolis term, as the strapdown) at the mid-step estimate;
  the IMU noise enters as the bias errors do (gyro noise through ``[R̂; v̂×R̂; p̂×R̂]``, accelerometer noise through
  ``[0; R̂; 0]``), ``Q_d = M dt + (A M + M Aᵀ) dt²/2 + A M Aᵀ dt³/3`` with ``M = G Q_c Gᵀ``. Without biases and
  the Earth's rate, ``A`` does not depend on the estimate: a wrong heading does not corrupt the propagation of
  the covariance (the ESKF's ``F`` contains ``−[R̂ f]×``, built from the wrong attitude).
* **Updates**: every measurement ``h(X)`` is linearised on the group, ``X = exp(−ξ) X̂``: ``H_ξ = H_c T`` where
  ``H_c`` is the Jacobian in the common coordinates :data:`ERR` (the ones the other cores use, one model per
  sensor in :mod:`vtvl_nav.measurements`) and ``T = ∂δx/∂ξ`` (:func:`to_common`):
  ``δp = p̂× ξ_R − ξ_p``, ``δv = v̂× ξ_R − ξ_v``, ``δθ = −ξ_R``. A position fix thus has ``H = [p̂×, 0, −I, 0, 0]``
  (the right-invariant error meets a left-invariant observation; the estimate-dependence is in ``H``, not in
  the propagation). Joseph form, χ² gate on the NIS.
* **Injection** on the group, ``X̂⁺ = exp(−δξ̂) X̂`` (so that ``X̂⁺ X⁻¹ = exp(ξ − δξ̂)`` to first order),
  ``b̂⁺ = b̂ + δb̂``, and the reset ``P ← J P Jᵀ``, ``J = I − ad(δξ̂)/2`` (the first-order right Jacobian of
  ``ξ ↦ log(exp(−δξ̂) exp(ξ))`` at ``ξ = δξ̂``, :func:`reset_jacobian`).
* ``covariance_common() = T P Tᵀ``; ``initialize`` maps the common prior with ``T⁻¹`` (exact inverse).

Every Jacobian is checked by finite differences on the group in ``tests/vtvl_nav/test_inekf.py``; the
derivation is in docs/navigation.md ("InEKF").
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vtvl_common.quaternion import exp_rotvec, mul, normalize, skew, to_rotmat

from .riekf import KernelCore, _strapdown, left_jacobian
from .se23 import error_dynamics_kernel

__all__ = ["InEKF", "to_common", "from_common", "ad", "reset_jacobian", "transition", "inekf_predict_kernel"]


@njit(cache=True)
def to_common(x: np.ndarray) -> np.ndarray:
    """``T`` (15×15): the common error ``δx`` (:data:`ERR`) of an invariant error ``(ξ, δb)`` at the estimate ``x``
    (16-float nominal state of :data:`vtvl_nav.riekf.XI`), to first order."""
    T = np.zeros((15, 15))
    Sp = skew(x[0:3])
    Sv = skew(x[3:6])
    for i in range(3):
        for j in range(3):
            T[i, j] = Sp[i, j]
            T[3 + i, j] = Sv[i, j]
        T[i, 6 + i] = -1.0
        T[3 + i, 3 + i] = -1.0
        T[6 + i, i] = -1.0
    for i in range(9, 15):
        T[i, i] = 1.0
    return T


@njit(cache=True)
def from_common(x: np.ndarray) -> np.ndarray:
    """``T⁻¹``: ``ξ_R = −δθ``, ``ξ_v = −δv − v̂× δθ``, ``ξ_p = −δp − p̂× δθ`` (biases unchanged)."""
    Ti = np.zeros((15, 15))
    Sp = skew(x[0:3])
    Sv = skew(x[3:6])
    for i in range(3):
        Ti[i, 6 + i] = -1.0
        Ti[3 + i, 3 + i] = -1.0
        Ti[6 + i, i] = -1.0
        for j in range(3):
            Ti[3 + i, 6 + j] = -Sv[i, j]
            Ti[6 + i, 6 + j] = -Sp[i, j]
    for i in range(9, 15):
        Ti[i, i] = 1.0
    return Ti


@njit(cache=True)
def ad(xi: np.ndarray) -> np.ndarray:
    """``ad_ξ`` (9×9) of the Lie algebra of SE₂(3): ``[ξ^, ζ^] = (ad_ξ ζ)^``;
    ``[[φ×, 0, 0], [ρ_v×, φ×, 0], [ρ_p×, 0, φ×]]``."""
    A = np.zeros((9, 9))
    F = skew(xi[0:3])
    V = skew(xi[3:6])
    P = skew(xi[6:9])
    for i in range(3):
        for j in range(3):
            A[i, j] = F[i, j]
            A[3 + i, 3 + j] = F[i, j]
            A[6 + i, 6 + j] = F[i, j]
            A[3 + i, j] = V[i, j]
            A[6 + i, j] = P[i, j]
    return A


@njit(cache=True)
def reset_jacobian(dxi: np.ndarray) -> np.ndarray:
    """``J`` (15×15) of the covariance reset after injecting ``δξ̂`` (module docstring): ``I − ad(δξ̂)/2`` on the
    group block, identity on the biases."""
    J = np.eye(15)
    a = ad(dxi[0:9])
    for i in range(9):
        for j in range(9):
            J[i, j] -= 0.5 * a[i, j]
    return J


@njit(cache=True)
def _inject(x: np.ndarray, dxi: np.ndarray) -> None:
    """In place ``X̂ ← exp(−δξ) X̂``, ``b̂ ← b̂ + δb``."""
    phi = -dxi[0:3]
    E = to_rotmat(exp_rotvec(phi))
    J = left_jacobian(phi)
    tv = -(J @ dxi[3:6])
    tp = -(J @ dxi[6:9])
    v = E @ x[3:6] + tv
    p = E @ x[0:3] + tp
    x[6:10] = normalize(mul(exp_rotvec(phi), x[6:10]))
    for i in range(3):
        x[i] = p[i]
        x[3 + i] = v[i]
    for i in range(6):
        x[10 + i] += dxi[9 + i]


@njit(cache=True)
def transition(A: np.ndarray, dt: float) -> np.ndarray:
    """``exp(A dt)`` to third order (exact when ``A`` is nilpotent of order 4, as without biases and Earth rate)."""
    Ad = A * dt
    A2 = Ad @ Ad
    return np.eye(15) + Ad + 0.5 * A2 + (A2 @ Ad) / 6.0


@njit(cache=True)
def _noise(A, R, v, p, dt, psd4):
    """Discrete process noise in the invariant coordinates (module docstring)."""
    M = np.zeros((15, 15))
    C = np.zeros((9, 3))  # gyro noise map with the rotation removed (R N Rᵀ = N I for isotropic noise)
    Sv = skew(v)
    Sp = skew(p)
    for i in range(3):
        C[i, i] = 1.0
        for j in range(3):
            C[3 + i, j] = Sv[i, j]
            C[6 + i, j] = Sp[i, j]
    Mg = C @ C.T
    for i in range(9):
        for j in range(9):
            M[i, j] = psd4[0] * Mg[i, j]
    for i in range(3):
        M[3 + i, 3 + i] += psd4[1]
        M[9 + i, 9 + i] += psd4[3]
        M[12 + i, 12 + i] += psd4[2]
    AM = A @ M
    return M * dt + (AM + AM.T) * (0.5 * dt * dt) + (AM @ A.T) * (dt * dt * dt / 3.0)


@njit(cache=True)
def inekf_predict_kernel(x, P, dt, gyro, accel, earth_n, g, psd4):
    """One prediction in place: the strapdown of ``x`` and ``P ← Φ P Φᵀ + Q_d``. Returns the compensated rate."""
    p0 = x[0:3].copy()
    v0 = x[3:6].copy()
    _R, Rm, _f, w = _strapdown(x, dt, gyro, accel, earth_n, g)
    g_n = np.zeros(3)
    g_n[2] = -g
    vm = 0.5 * (v0 + x[3:6])
    pm = 0.5 * (p0 + x[0:3])
    A = error_dynamics_kernel(Rm, vm, pm, g_n, earth_n, False)
    Phi = transition(A, dt)
    Pn = Phi @ P @ Phi.T + _noise(A, Rm, vm, pm, dt, psd4)
    for i in range(15):
        for j in range(i, 15):
            s = 0.5 * (Pn[i, j] + Pn[j, i])
            P[i, j] = s
            P[j, i] = s
    return w


@njit(cache=True)
def inekf_update_kernel(x, P, y, Hc, Rm, gate):
    """Joseph update with ``H = H_c T``, injection on the group and covariance reset, in place.

    ``Hc``: Jacobian of the measurement in the common coordinates :data:`ERR`. Returns ``(nis, accepted)``.
    """
    H = Hc @ to_common(x)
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
    dxi = K @ y
    IKH = np.eye(15) - K @ H
    Pn = IKH @ P @ IKH.T + K @ Rm @ K.T
    _inject(x, dxi)
    J = reset_jacobian(dxi)
    Pn = J @ Pn @ J.T
    for i in range(15):
        for j in range(i, 15):
            s = 0.5 * (Pn[i, j] + Pn[j, i])
            P[i, j] = s
            P[j, i] = s
    return nis, True


def inject(x: np.ndarray, dxi: np.ndarray) -> np.ndarray:
    """``exp(−δξ) X̂`` and ``b̂ + δb`` as a new 16-float state (tests)."""
    out = np.array(x, dtype=np.float64)
    _inject(out, np.ascontiguousarray(dxi, dtype=np.float64))
    return out


class InEKF(KernelCore):
    """Right-invariant EKF on SE₂(3) with additive biases (module docstring), a :class:`FilterCore`.

    The measurement models, the strapdown and the state layout are :class:`vtvl_nav.riekf.KernelCore`'s; this class
    names its kernels (covariance ``P`` in the invariant coordinates ``(ξ_R, ξ_v, ξ_p, δb_a, δb_g)``, updates with
    ``H = H_c T``) and maps the covariance to and from the common coordinates.

    Parameters
    ----------
    cfg : NavConfig
        IMU noise model and site (as :class:`vtvl_nav.riekf.RIEKF`).
    """

    name = "inekf"
    _predict = staticmethod(inekf_predict_kernel)
    _update = staticmethod(inekf_update_kernel)

    def initialize(self, p_n, v_n, q_nb, accel_bias_b, gyro_bias_b, P_common) -> None:
        """Set the estimate and map the common covariance to the invariant coordinates (``T⁻¹ P T⁻ᵀ``)."""
        self._set_state(p_n, v_n, q_nb, accel_bias_b, gyro_bias_b)
        Ti = from_common(self.x)
        P = Ti @ np.asarray(P_common, dtype=np.float64) @ Ti.T
        self.P = 0.5 * (P + P.T)

    def covariance_common(self) -> np.ndarray:
        """``T P Tᵀ``: the covariance in the common coordinates :data:`ERR`."""
        T = to_common(self.x)
        P = T @ self.P @ T.T
        return 0.5 * (P + P.T)
