"""Quaternion helpers against independent references (scipy Rotation, definitions)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vtvl_common import quaternion as Q

rng = np.random.default_rng(1)


def _rand_q():
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _scipy(q):  # scipy is scalar-last
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


@pytest.mark.parametrize("_", range(5))
def test_rotmat_rotate_and_product_match_scipy(_):
    p, q = _rand_q(), _rand_q()
    v = rng.normal(size=3)
    np.testing.assert_allclose(Q.to_rotmat(q), _scipy(q).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(Q.rotate(q, v), _scipy(q).apply(v), atol=1e-12)
    np.testing.assert_allclose(Q.rotate_inv(q, v), _scipy(q).inv().apply(v), atol=1e-12)
    # Hamilton: R(p ⊗ q) = R(p) R(q)
    np.testing.assert_allclose(Q.to_rotmat(Q.mul(p, q)), Q.to_rotmat(p) @ Q.to_rotmat(q), atol=1e-12)
    np.testing.assert_allclose(Q.mul(q, Q.conj(q)), Q.IDENTITY, atol=1e-12)


def test_exp_log_round_trip_and_small_angles():
    for phi in (rng.normal(size=3), np.array([1e-10, -2e-10, 0.0]), np.array([0.0, 0.0, 3.1])):
        q = Q.exp_rotvec(phi)
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14
        np.testing.assert_allclose(Q.log_rotvec(q), phi, atol=1e-12)
        np.testing.assert_allclose(Q.to_rotmat(q), Rotation.from_rotvec(phi).as_matrix(), atol=1e-12)


def test_tilt_and_skew():
    q = Q.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.3)
    assert Q.tilt_angle(q) == pytest.approx(0.3)
    assert Q.tilt_angle(Q.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.pi)) == pytest.approx(np.pi)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(Q.skew(a) @ b, np.cross(a, b), atol=1e-14)
