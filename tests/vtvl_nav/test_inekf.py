"""The InEKF on SE₂(3): every Jacobian by finite differences on the group, the covariance propagation against two
strapdowns stepped side by side, the injection against the group product, the common-coordinate mapping."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from vtvl_common.earth import G0_M_S2
from vtvl_common.ranging import BEAM_DOWN_B
from vtvl_nav import inekf, se23
from vtvl_nav.measurements import H_POS, H_VEL, range_model
from vtvl_nav.riekf import XI, _strapdown, state_error


def _rand_state(rng, p_scale=30.0, v_scale=10.0):
    x = np.zeros(16)
    x[XI.P] = rng.normal(size=3) * p_scale
    x[XI.V] = rng.normal(size=3) * v_scale
    x[XI.Q] = Rotation.from_rotvec(rng.normal(size=3)).as_quat(scalar_first=True)
    x[XI.BA] = rng.normal(size=3) * 0.05
    x[XI.BG] = rng.normal(size=3) * 0.01
    return x


def _X(x):
    return se23.make(Rotation.from_quat(x[XI.Q], scalar_first=True).as_matrix(), x[XI.V], x[XI.P])


def _state(X, ba, bg):
    R, v, p = se23.split(X)
    return np.concatenate([p, v, Rotation.from_matrix(R).as_quat(scalar_first=True), ba, bg])


def _truth(x, e):
    """The true state whose invariant error from the estimate ``x`` is ``e`` = (ξ, δb): ``X = exp(−ξ) X̂``."""
    X = se23.exp(-np.asarray(e[0:9])) @ _X(x)
    return _state(X, x[XI.BA] + e[9:12], x[XI.BG] + e[12:15])


def _errors(x_hat, x_true):
    """(ξ, δb) of an estimate against the truth: ``ξ = log(X̂ X⁻¹)``."""
    xi = se23.right_invariant_error(_X(x_hat), _X(x_true))
    return np.concatenate([xi, x_true[XI.BA] - x_hat[XI.BA], x_true[XI.BG] - x_hat[XI.BG]])


def _fd(fun, n=15, h=1e-6):
    cols = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        cols.append((np.atleast_1d(fun(e)) - np.atleast_1d(fun(-e))) / (2 * h))
    return np.array(cols).T


def test_the_common_coordinates_are_the_derivative_of_the_group_error():
    rng = np.random.default_rng(0)
    for _ in range(10):
        x = _rand_state(rng)
        T = inekf.to_common(x)
        J = _fd(lambda e, x=x: state_error(_truth(x, e), x))
        np.testing.assert_allclose(T, J, atol=1e-6)
        np.testing.assert_allclose(inekf.from_common(x) @ T, np.eye(15), atol=1e-12)


def test_measurement_jacobians_on_the_group():
    """``H_c T`` against finite differences of the measurement of ``exp(−ξ) X̂`` (range, position, velocity)."""
    rng = np.random.default_rng(1)
    lever = np.array([0.0, 0.05, -0.4])
    for _ in range(10):
        x = _rand_state(rng)
        x[2] = abs(x[2]) + 5.0  # above the ground
        x[XI.Q] = Rotation.from_rotvec(rng.normal(size=3) * 0.3).as_quat(scalar_first=True)  # beam pointing down
        T = inekf.to_common(x)
        _rho, Hr = range_model(x[XI.P], x[XI.Q], lever, BEAM_DOWN_B)
        fr = _fd(lambda e, x=x: range_model(_truth(x, e)[XI.P], _truth(x, e)[XI.Q], lever, BEAM_DOWN_B)[0])
        np.testing.assert_allclose(Hr @ T, fr, atol=1e-6)
        np.testing.assert_allclose(H_POS @ T, _fd(lambda e, x=x: _truth(x, e)[XI.P]), atol=1e-6)
        np.testing.assert_allclose(H_VEL @ T, _fd(lambda e, x=x: _truth(x, e)[XI.V]), atol=1e-6)
        # the invariant forms the module docstring states
        np.testing.assert_allclose((H_POS @ T)[:, 0:9], np.hstack([se23.skew(x[XI.P]), 0 * T[:3, :3], -np.eye(3)]))


def test_ad_is_the_derivative_of_the_adjoint():
    rng = np.random.default_rng(2)
    for _ in range(10):
        xi = rng.normal(size=9)
        np.testing.assert_allclose(expm(inekf.ad(xi)), se23.adjoint(se23.exp(xi)), atol=1e-9, rtol=1e-9)
        z = rng.normal(size=9)
        W, Z = se23.wedge(xi), se23.wedge(z)
        np.testing.assert_allclose(W @ Z - Z @ W, se23.wedge(inekf.ad(xi) @ z), atol=1e-12)


def test_injection_is_the_group_product_and_the_reset_its_jacobian():
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = _rand_state(rng)
        d = np.concatenate([rng.normal(size=9) * 0.05, rng.normal(size=6) * 0.01])
        xp = inekf.inject(x, d)
        np.testing.assert_allclose(_X(xp), se23.exp(-d[0:9]) @ _X(x), atol=1e-12)
        np.testing.assert_allclose(xp[10:16], x[10:16] + d[9:15], atol=1e-15)
        # new error after the injection, as a function of the old: ξ⁺ = log(exp(−δξ̂) exp(ξ)) around ξ = δξ̂
        J = _fd(lambda e, d=d: se23.log(se23.exp(-d[0:9]) @ se23.exp(d[0:9] + e)), n=9)
        # first order in |δξ̂| (= 0.05·3): the residual is O(|δξ̂|²)
        np.testing.assert_allclose(inekf.reset_jacobian(d)[0:9, 0:9], J, atol=0.02)
        assert np.abs(J - np.eye(9)).max() > 0.01  # the reset matters at this size (a test that can fail)


@pytest.mark.parametrize("earth", [False, True])
def test_covariance_propagation_follows_two_strapdowns(earth):
    """A rank-one covariance ``e eᵀ`` propagated by the kernel without noise is ``(Φ e)(Φ e)ᵀ``; ``Φ e`` must be
    the error of two states stepped through the same strapdown (the mean the filter flies), high rates, an
    exaggerated frame rate (0.3 rad/s) and a fast vehicle far from the origin. With the frame turning, the body does
    not turn in it (gyro = bias + frame rate) and the step is 1 ms: the strapdown removes the frame's rate with
    the step's initial attitude, a scheme whose own local error, ``|ω| dt/2`` of the Earth-rate terms (measured:
    it falls as dt², the terms as dt), would otherwise show at this exaggerated rate. At the Earth's 7e-5 rad/s it
    is nothing; the body rates are exercised without it."""
    rng = np.random.default_rng(4)
    earth_n = np.array([0.1, -0.2, 0.25]) if earth else np.zeros(3)
    dt = 0.001 if earth else 0.005
    for _ in range(10):
        x = _rand_state(rng, p_scale=200.0, v_scale=50.0)
        R = Rotation.from_quat(x[XI.Q], scalar_first=True).as_matrix()
        gyro = x[XI.BG] + R.T @ earth_n if earth else rng.normal(size=3) * 3.0
        accel = rng.normal(size=3) * 5.0 + np.array([0.0, 0.0, 9.8])
        e = np.concatenate([rng.normal(size=9), rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.05]) * 1e-6
        xt = _truth(x, e)
        xh1, xt1 = x.copy(), xt.copy()
        _strapdown(xh1, dt, gyro, accel, earth_n, G0_M_S2)
        _strapdown(xt1, dt, gyro, accel, earth_n, G0_M_S2)
        u_ref = _errors(xh1, xt1)
        P = np.outer(e, e)
        inekf.inekf_predict_kernel(x.copy(), P, dt, gyro, accel, earth_n, G0_M_S2, np.zeros(4))
        # Φ e up to its sign, from the rank-one result
        k = int(np.argmax(np.abs(u_ref)))
        u = P[:, k] / np.sqrt(P[k, k]) * np.sign(u_ref[k])
        tol = 2e-4 * np.abs(u_ref).max()
        np.testing.assert_allclose(u, u_ref, atol=tol)
        # and the error did change over the step by far more than the tolerance (the check is not of the identity)
        assert np.abs(u_ref - e).max() > 10.0 * tol
