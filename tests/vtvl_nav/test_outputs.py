"""Covariances published with /nav/odom, against a Monte Carlo of the true body-frame velocity."""

from __future__ import annotations

import numpy as np

from vtvl_common.quaternion import exp_rotvec, mul, to_rotmat
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import ERR, NavState
from vtvl_nav.outputs import odom_covariances


def test_twist_covariance_includes_the_attitude_error():
    rng = np.random.default_rng(4)
    q = exp_rotvec(np.array([0.2, -0.1, 0.4]))
    v = np.array([3.0, -2.0, 45.0])
    L = rng.normal(size=(15, 15)) * 0.005  # attitude std ~1 deg: first order holds
    P = L @ L.T + np.eye(15) * 1e-6
    s = NavState(0.0, np.zeros(3), v, q, np.zeros(3), np.zeros(3), np.zeros(3), P, "flight")
    _, twist = odom_covariances(s, NavConfig())
    # Monte Carlo: draw true (v, θ) around the estimate, map to the true body-frame velocity
    e = rng.multivariate_normal(np.zeros(15), P, size=100_000)
    vb = np.empty((len(e), 3))
    for i, ei in enumerate(e):
        qt = mul(exp_rotvec(ei[ERR.TH]), q)
        vb[i] = to_rotmat(qt).T @ (v + ei[ERR.V])
    mc = np.cov(vb.T)
    np.testing.assert_allclose(twist[:3, :3], mc, rtol=0.03, atol=0.02 * np.abs(mc).max())
    # the velocity block alone would miss the attitude part along the large velocity
    r = to_rotmat(q)
    only_v = r.T @ P[ERR.V, ERR.V] @ r
    assert np.max(np.abs(only_v - mc)) > 10 * np.max(np.abs(twist[:3, :3] - mc))
