"""SE₂(3), the group of IMU extended poses, and the right-invariant error dynamics of the strapdown (ROS-free).

The foundation of the invariant EKF of issue 8 (Barrau & Bonnabel 2017, "The invariant extended Kalman filter as
a stable observer"; Hartley et al. 2020, "Contact-aided invariant extended Kalman filtering for robot state
estimation"). No well-kept Python library offers SE₂(3) (jaxlie, sophuspy and pypose stop at SE(3); manif's Python
bindings are not on the package index), so the group operations are written here on the SO(3) helpers the
project has, and the tests check them against ``scipy.linalg.expm`` of the matrix Lie algebra.

Elements are 5×5 matrices ``X = [[R, v, p], [0, 1, 0], [0, 0, 1]]`` (attitude body → n, velocity and position in
n). Tangent vectors ``ξ = (φ, ρ_v, ρ_p)`` (9), ``ξ^ = [[φ×, ρ_v, ρ_p], [0, 0, 0], [0, 0, 0]]``:

* ``exp(ξ) = (Exp φ, J_l(φ) ρ_v, J_l(φ) ρ_p)``, :func:`log` its inverse (``J_l`` the left Jacobian of SO(3));
* ``Ad_X = [[R, 0, 0], [v× R, R, 0], [p× R, 0, R]]``, so ``X exp(ξ) X⁻¹ = exp(Ad_X ξ)``.

**The right-invariant error** ``η = X̂ X⁻¹`` (true ``X``, estimate ``X̂``), with ``η = exp(ξ)`` and the biases'
errors additive, ``b = b̂ + δb`` (as in :data:`vtvl_nav.interface.ERR`). For the strapdown in a local-level frame
that turns with the Earth at ``ω`` (n axes),

    Ṙ = R (ω_m − b_g)× − ω× R,   v̇ = R (a_m − b_a) + g − 2 ω× v,   ṗ = v,

the first-order error dynamics are ``d/dt (ξ, δb_a, δb_g) = A (ξ, δb_a, δb_g)`` with (:func:`error_dynamics`)

    ξ̇_R = −ω× ξ_R                          + R̂ δb_g
    ξ̇_v = g× ξ_R + v̂× ω× ξ_R − 2 ω× ξ_v   + R̂ δb_a + v̂× R̂ δb_g
    ξ̇_p = ξ_v − p̂× ω× ξ_R                  + p̂× R̂ δb_g

Without the Earth's rate and the biases the matrix does not depend on the estimate (``[[0,0,0],[g×,0,0],[0,I,0]]``):
the property that makes the filter's linearisation exact along any trajectory. The bias columns (the "imperfect"
IEKF) and the Earth-rate terms bring the estimate back in, as the literature says they must.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.spatial.transform import Rotation

from vtvl_common.quaternion import skew

from .riekf import left_jacobian

__all__ = [
    "make",
    "split",
    "wedge",
    "exp",
    "log",
    "inverse",
    "adjoint",
    "so3_left_jacobian_inverse",
    "right_invariant_error",
    "error_dynamics",
    "error_dynamics_kernel",
]


def make(R: np.ndarray, v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The 5×5 element of attitude ``R``, velocity ``v`` and position ``p``."""
    X = np.eye(5)
    X[:3, :3] = R
    X[:3, 3] = v
    X[:3, 4] = p
    return X


def split(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(R, v, p)`` of an element (copies)."""
    return X[:3, :3].copy(), X[:3, 3].copy(), X[:3, 4].copy()


def wedge(xi: np.ndarray) -> np.ndarray:
    """``ξ^``, the 5×5 Lie-algebra matrix of a tangent vector ``(φ, ρ_v, ρ_p)``."""
    xi = np.asarray(xi, dtype=np.float64)
    W = np.zeros((5, 5))
    W[:3, :3] = skew(np.ascontiguousarray(xi[0:3]))
    W[:3, 3] = xi[3:6]
    W[:3, 4] = xi[6:9]
    return W


def so3_left_jacobian_inverse(phi: np.ndarray) -> np.ndarray:
    """The inverse of SO(3)'s left Jacobian (:func:`vtvl_nav.riekf.left_jacobian`),
    ``J_l(φ)⁻¹ = I − φ×/2 + (1/a² − (1 + cos a)/(2 a sin a)) φ×²`` (series below 1e-4 rad; |φ| < π)."""
    phi = np.ascontiguousarray(phi, dtype=np.float64)
    a2 = float(phi @ phi)
    a = math.sqrt(a2)
    S = skew(phi)
    if a < 1e-4:
        c = 1.0 / 12.0 + a2 / 720.0
    else:
        c = 1.0 / a2 - (1.0 + math.cos(a)) / (2.0 * a * math.sin(a))
    return np.eye(3) - 0.5 * S + c * (S @ S)


def exp(xi: np.ndarray) -> np.ndarray:
    """The group exponential ``exp(ξ^)`` (closed form; equals the matrix exponential of :func:`wedge`)."""
    xi = np.asarray(xi, dtype=np.float64)
    phi = xi[0:3]
    J = left_jacobian(np.ascontiguousarray(phi))
    return make(Rotation.from_rotvec(phi).as_matrix(), J @ xi[3:6], J @ xi[6:9])


def log(X: np.ndarray) -> np.ndarray:
    """The group logarithm: the tangent vector ``(φ, ρ_v, ρ_p)`` with ``exp(ξ) = X`` and ``|φ| ≤ π``."""
    R, v, p = split(X)
    phi = Rotation.from_matrix(R).as_rotvec()
    Ji = so3_left_jacobian_inverse(phi)
    return np.concatenate([phi, Ji @ v, Ji @ p])


def inverse(X: np.ndarray) -> np.ndarray:
    """``X⁻¹ = (Rᵀ, −Rᵀ v, −Rᵀ p)``."""
    R, v, p = split(X)
    return make(R.T, -R.T @ v, -R.T @ p)


def adjoint(X: np.ndarray) -> np.ndarray:
    """``Ad_X`` (9×9): ``X exp(ξ) X⁻¹ = exp(Ad_X ξ)``."""
    R, v, p = split(X)
    A = np.zeros((9, 9))
    for i in range(3):
        A[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = R
    A[3:6, 0:3] = skew(np.ascontiguousarray(v)) @ R
    A[6:9, 0:3] = skew(np.ascontiguousarray(p)) @ R
    return A


def right_invariant_error(X_hat: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``log(X̂ X⁻¹)``: the right-invariant error of estimate ``X̂`` against the truth ``X`` (9)."""
    return log(X_hat @ inverse(X))


def error_dynamics(
    R_hat: np.ndarray,
    v_hat: np.ndarray,
    p_hat: np.ndarray,
    g_n: np.ndarray,
    omega_n: np.ndarray,
    coriolis: bool = True,
):
    """``A`` (15×15) of the right-invariant error with additive bias errors, order ``(ξ_R, ξ_v, ξ_p, δb_a, δb_g)``
    (module docstring). ``g_n``: gravity in n (``(0, 0, −g)``); ``omega_n``: the n frame's rate (the Earth's).

    ``coriolis=False``: the strapdown without the ``−2 ω× v`` term (the project's flat, non-rotating plant, whose
    navigation removes the Earth's rate from the gyro only, :func:`vtvl_nav.riekf.predict_kernel`); then
    ``ξ̇_v = (g× − v̂× ω×) ξ_R + R̂ δb_a + v̂× R̂ δb_g`` (the ``ξ_v`` column loses ``−2 ω×``)."""
    f = np.ascontiguousarray
    return error_dynamics_kernel(
        f(R_hat, dtype=np.float64),
        f(v_hat, dtype=np.float64),
        f(p_hat, dtype=np.float64),
        f(g_n, dtype=np.float64),
        f(omega_n, dtype=np.float64),
        bool(coriolis),
    )


@njit(cache=True)
def error_dynamics_kernel(R, v_hat, p_hat, g_n, omega_n, coriolis):
    """:func:`error_dynamics` on contiguous float64 arrays (numba; used by the InEKF's prediction)."""
    Z = np.zeros((15, 15))
    G, W = skew(g_n), skew(omega_n)
    V, P = skew(v_hat), skew(p_hat)
    VW = V @ W
    for i in range(3):
        for j in range(3):
            Z[i, j] = -W[i, j]
            Z[i, 12 + j] = R[i, j]
            Z[3 + i, j] = G[i, j] + VW[i, j] if coriolis else G[i, j] - VW[i, j]
            if coriolis:
                Z[3 + i, 3 + j] = -2.0 * W[i, j]
            Z[3 + i, 9 + j] = R[i, j]
        Z[6 + i, 3 + i] = 1.0
    PW = P @ W
    VR = V @ R
    PR = P @ R
    for i in range(3):
        for j in range(3):
            Z[3 + i, 12 + j] = VR[i, j]
            Z[6 + i, j] = -PW[i, j]
            Z[6 + i, 12 + j] = PR[i, j]
    return Z
