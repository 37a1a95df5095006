"""SE₂(3) against independent references: the matrix exponential of the Lie algebra, the adjoint's defining
identity, and the right-invariant error dynamics against two strapdowns integrated side by side."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from vtvl_common.quaternion import skew
from vtvl_nav import se23
from vtvl_nav.riekf import left_jacobian


def _xi(rng, scale=1.0):
    return rng.normal(size=9) * scale


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 0.3, 1.0, 2.5])
def test_exp_is_the_matrix_exponential_and_log_inverts_it(scale):
    rng = np.random.default_rng(int(scale * 1e6) % 1000)
    for _ in range(20):
        xi = _xi(rng, scale)
        xi[0:3] *= min(1.0, 3.0 / max(np.linalg.norm(xi[0:3]), 1e-12))  # |φ| < π for a unique log
        X = se23.exp(xi)
        np.testing.assert_allclose(X, expm(se23.wedge(xi)), atol=1e-12, rtol=1e-10)
        np.testing.assert_allclose(se23.log(X), xi, atol=1e-9, rtol=1e-9)


def test_inverse_and_the_left_jacobians():
    rng = np.random.default_rng(1)
    for _ in range(20):
        X = se23.exp(_xi(rng))
        np.testing.assert_allclose(X @ se23.inverse(X), np.eye(5), atol=1e-12)
        phi = rng.normal(size=3)
        J = left_jacobian(phi)
        np.testing.assert_allclose(J @ se23.so3_left_jacobian_inverse(phi), np.eye(3), atol=1e-12)
        # J_l by its definition: Exp(φ + ε) ≈ Exp(J_l(φ) ε) Exp(φ)
        eps = rng.normal(size=3) * 1e-6
        lhs = Rotation.from_rotvec(phi + eps).as_matrix()
        rhs = Rotation.from_rotvec(J @ eps).as_matrix() @ Rotation.from_rotvec(phi).as_matrix()
        np.testing.assert_allclose(lhs, rhs, atol=1e-11)


def test_the_adjoint_moves_a_tangent_vector_across_an_element():
    rng = np.random.default_rng(2)
    for _ in range(20):
        X = se23.exp(_xi(rng))
        xi = _xi(rng, 0.5)
        np.testing.assert_allclose(
            X @ se23.exp(xi) @ se23.inverse(X), se23.exp(se23.adjoint(X) @ xi), atol=1e-10, rtol=1e-10
        )


# ----------------------------------------------------------------------------------------------- dynamics
G_N = np.array([0.0, 0.0, -9.80665])


def _deriv(X, b_a, b_g, omega_m, a_m, w_n, coriolis=True):
    """The strapdown of the module docstring in a frame turning at ``w_n``: (Ṙ, v̇, ṗ)."""
    R, v, _p = se23.split(X)
    Rd = R @ skew(omega_m - b_g) - skew(w_n) @ R
    vd = R @ (a_m - b_a) + G_N - (2.0 * skew(w_n) @ v if coriolis else 0.0)
    return Rd, vd, v


def _step(X, b_a, b_g, omega_m, a_m, w_n, dt, coriolis=True):
    """One RK4 step of the strapdown (the rotation re-orthonormalised), independent of the module's algebra."""

    def f(Y):
        Rd, vd, pd = _deriv(Y, b_a, b_g, omega_m, a_m, w_n, coriolis)
        D = np.zeros((5, 5))
        D[:3, :3], D[:3, 3], D[:3, 4] = Rd, vd, pd
        return D

    k1 = f(X)
    k2 = f(X + 0.5 * dt * k1)
    k3 = f(X + 0.5 * dt * k2)
    k4 = f(X + dt * k3)
    Y = X + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    u, _s, vt = np.linalg.svd(Y[:3, :3])
    Y[:3, :3] = u @ vt
    return Y


@pytest.mark.parametrize("earth,coriolis", [(False, True), (True, True), (True, False)])
def test_error_dynamics_match_two_strapdowns_flown_side_by_side(earth, coriolis):
    """Fly a truth and an estimate from a small right-invariant error (and bias errors) through the same IMU
    samples; the error's rate, by central differences, is ``A`` times the error. An exaggerated frame rate
    (0.3 rad/s) makes a wrong Earth-rate term show."""
    rng = np.random.default_rng(3)
    w_n = np.array([0.1, -0.2, 0.25]) if earth else np.zeros(3)
    for _ in range(5):
        X_hat = se23.exp(np.concatenate([rng.normal(size=3), rng.normal(size=3) * 5, rng.normal(size=3) * 20]))
        ba_hat, bg_hat = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.01
        omega_m, a_m = rng.normal(size=3) * 2.0, rng.normal(size=3) * 5.0 + np.array([0, 0, 9.8])
        e = np.concatenate([rng.normal(size=9), rng.normal(size=3), rng.normal(size=3) * 0.2]) * 1e-5
        X = se23.inverse(se23.exp(e[0:9])) @ X_hat  # η = X̂ X⁻¹ = exp(ξ)
        b_a, b_g = ba_hat + e[9:12], bg_hat + e[12:15]
        h = 1e-4

        ends = []
        for dt in (h, -h):
            Xh = _step(X_hat, ba_hat, bg_hat, omega_m, a_m, w_n, dt, coriolis)
            Xt = _step(X, b_a, b_g, omega_m, a_m, w_n, dt, coriolis)
            ends.append(se23.right_invariant_error(Xh, Xt))
        rate = (ends[0] - ends[1]) / (2 * h)
        R, v, p = se23.split(X_hat)
        A = se23.error_dynamics(R, v, p, G_N, w_n, coriolis)
        predicted = (A @ e)[0:9]
        # first order: the residual is O(|e|²) ~ 1e-10 against rates ~1e-5
        np.testing.assert_allclose(rate, predicted, atol=2e-8 * max(1.0, np.abs(predicted).max() / 1e-5))
    # without the biases' and the frame's terms the matrix does not depend on the estimate
    A0 = se23.error_dynamics(np.eye(3), np.ones(3), np.ones(3), G_N, np.zeros(3))[0:9, 0:9]
    A1 = se23.error_dynamics(
        Rotation.from_rotvec([0.3, 1, 2]).as_matrix(), np.array([5.0, -3, 2]), np.array([10.0, 4, -1]), G_N, np.zeros(3)
    )[0:9, 0:9]
    np.testing.assert_array_equal(A0, A1)
