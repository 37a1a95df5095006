"""The UKF on filterpy against independent references: the Kalman update for linear measurements (the unscented
transform is exact for them), the linearised prediction for a small covariance, sequential updates at one instant
equal to the joint update (filterpy's stale sigma points would break it), the gate, the rotation-vector unwrap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vtvl_nav.config import NavConfig
from vtvl_nav.riekf import RIEKF
from vtvl_nav.ukf import UKF, unwrap_rotvec

CFG = NavConfig()


def _prior(rng, scale=1.0):
    A = rng.normal(size=(15, 15)) * 0.1
    P = (A @ A.T + np.diag([0.5] * 6 + [0.01] * 3 + [1e-3] * 3 + [1e-5] * 3)) * scale
    p = rng.normal(size=3) * 5.0
    v = rng.normal(size=3)
    q = Rotation.from_rotvec(rng.normal(size=3)).as_quat(scalar_first=True)
    ba, bg = rng.normal(size=3) * 0.02, rng.normal(size=3) * 0.002
    return p, v, q, ba, bg, P


def _pair(args):
    u, r = UKF(CFG), RIEKF(CFG)
    u.initialize(*args)
    r.initialize(*args)
    return u, r


def _same(u, r, atol_x=1e-9, rtol_P=1e-8):
    for a, b in zip(u.state(), r.state(), strict=True):
        np.testing.assert_allclose(a, b, atol=atol_x)
    Pu, Pr = u.covariance_common(), r.covariance_common()
    np.testing.assert_allclose(Pu, Pr, atol=rtol_P * np.abs(Pr).max())


def test_linear_updates_equal_the_kalman_update():
    """Position and velocity are linear in the state: the UKF's update must be the Kalman update (the RIEKF's, in
    the same coordinates), attitude and bias corrections included through the cross-covariances."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        u, r = _pair(_prior(rng))
        z, R = rng.normal(size=3) * 2.0, np.diag([0.3, 0.2, 0.5])
        a, b = u.update_position(z, R, math.inf), r.update_position(z, R, math.inf)
        assert a.accepted and b.accepted and a.nis == pytest.approx(b.nis, rel=1e-9)
        _same(u, r, atol_x=1e-8, rtol_P=1e-6)  # the reset of the attitude is to first order in both
        z = rng.normal(size=3)
        a, b = u.update_velocity(z, 0.05 * np.eye(3), math.inf), r.update_velocity(z, 0.05 * np.eye(3), math.inf)
        assert a.nis == pytest.approx(b.nis, rel=1e-6)
        _same(u, r, atol_x=1e-7, rtol_P=1e-5)


def test_sequential_updates_at_one_instant_equal_the_joint_update():
    """Two position fixes at one instant, applied one after the other, equal one update with both stacked — for a
    Kalman filter exactly. filterpy's update alone would reuse the sigma points of the last predict for the second
    fix (the prior's, not the first posterior's) and miss it; the core redraws them."""
    rng = np.random.default_rng(1)
    args = _prior(rng)
    u = UKF(CFG)
    u.initialize(*args)
    z1, z2, R = rng.normal(size=3), rng.normal(size=3), 0.4 * np.eye(3)
    u.update_position(z1, R, math.inf)
    u.update_position(z2, R, math.inf)
    # the joint update of a linear measurement: the textbook Kalman filter, by hand
    x = np.concatenate([args[0], args[1], np.zeros(3), args[3], args[4]])
    P = args[5]
    H = np.vstack([np.hstack([np.eye(3), np.zeros((3, 12))])] * 2)
    Rj = np.kron(np.eye(2), R)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + Rj)
    xj = x + K @ (np.concatenate([z1, z2]) - H @ x)
    Pj = (np.eye(15) - K @ H) @ P
    p, v, _q, ba, bg = u.state()
    np.testing.assert_allclose(np.concatenate([p, v, ba, bg]), np.r_[xj[0:6], xj[9:15]], atol=1e-6)
    np.testing.assert_allclose(u.covariance_common()[0:6, 0:6], Pj[0:6, 0:6], atol=1e-6)


def test_prediction_with_a_small_covariance_is_the_linearised_one():
    """For a small covariance the unscented transform reduces to the linearisation: after 50 steps of a turning,
    accelerating flight the UKF's covariance matches the RIEKF's (the same strapdown and noise model)."""
    rng = np.random.default_rng(2)
    p, v, q, ba, bg, P = _prior(rng, scale=1e-6)
    u, r = _pair((p, v, q, ba, bg, P))
    dt = 1.0 / CFG.imu.rate_hz
    for _ in range(50):
        gyro = np.array([0.5, -0.3, 1.0]) + rng.normal(size=3) * 0.01
        accel = np.array([0.5, 0.2, 15.0])
        u.predict(dt, gyro, accel)
        r.predict(dt, gyro, accel)
    # the means differ by the second-order term the UKF keeps and the EKF drops, O(P) ~ 1e-6
    for a, b in zip(u.state(), r.state(), strict=True):
        np.testing.assert_allclose(a, b, atol=2e-6)
    Pu, Pr = u.covariance_common(), r.covariance_common()
    np.testing.assert_allclose(Pu, Pr, rtol=0, atol=2e-3 * np.abs(np.diag(Pr)).max())
    # the diagonal, where every term has a scale of its own, to 0.5 %
    np.testing.assert_allclose(np.diag(Pu), np.diag(Pr), rtol=5e-3)


def test_gate_and_bad_readings_leave_the_filter_untouched():
    rng = np.random.default_rng(3)
    u = UKF(CFG)
    u.initialize(*_prior(rng))
    before = [a.copy() for a in u.state()], u.covariance_common()
    res = u.update_position(np.array([500.0, 0.0, 0.0]), 0.01 * np.eye(3), 25.0)
    assert not res.accepted and res.nis > 25.0
    res = u.update_baro(math.nan, 4.0, 16.0)
    assert not res.accepted
    for a, b in zip(u.state(), before[0], strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(u.covariance_common(), before[1])


def test_unwrap_keeps_a_rotation_vector_continuous_across_pi():
    rng = np.random.default_rng(4)
    for _ in range(50):
        ref = rng.normal(size=3)
        ref *= rng.uniform(2.5, 5.0) / np.linalg.norm(ref)  # beyond π: where log wraps
        r = Rotation.from_rotvec(ref).as_rotvec()  # |r| <= π
        out = unwrap_rotvec(r, ref)
        # the same rotation, and the representative nearest the reference (here: the reference itself)
        np.testing.assert_allclose(
            Rotation.from_rotvec(out).as_matrix(), Rotation.from_rotvec(r).as_matrix(), atol=1e-9
        )
        np.testing.assert_allclose(out, ref, atol=1e-9)
