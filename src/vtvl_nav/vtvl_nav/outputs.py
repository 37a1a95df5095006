"""From a :class:`~vtvl_nav.interface.NavState` to the covariance blocks the ROS messages carry (ROS-free)."""

from __future__ import annotations

import numpy as np

from vtvl_common.quaternion import skew, to_rotmat
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import ERR, NavState

__all__ = ["odom_covariances", "bias_covariances"]


def odom_covariances(s: NavState, cfg: NavConfig) -> tuple[np.ndarray, np.ndarray]:
    """``(pose 6x6, twist 6x6)`` for nav_msgs/Odometry.

    Pose: (position in world, rotation error in world) from P. Twist, in ``base_link`` as Odometry defines
    it: the body-frame velocity ``v_b = R^T v``, whose error ``R^T (δv + [v]x δθ)`` carries the attitude
    uncertainty too, and the rate uncertainty (gyro noise plus gyro-bias variance); the velocity/rate
    cross terms are left zero.
    """
    P = s.P
    pose = np.zeros((6, 6))
    pose[:3, :3] = P[ERR.P, ERR.P]
    pose[:3, 3:] = P[ERR.P, ERR.TH]
    pose[3:, :3] = P[ERR.TH, ERR.P]
    pose[3:, 3:] = P[ERR.TH, ERR.TH]
    r = to_rotmat(np.asarray(s.q_nb, dtype=float))
    # v_b = R^T v: with q_true = exp(δθ/2) ⊗ q, δv_b = R^T (δv + [v]x δθ) to first order
    a = np.hstack([np.eye(3), skew(np.asarray(s.v_n, dtype=float))])
    vt = np.r_[np.arange(ERR.V.start, ERR.V.stop), np.arange(ERR.TH.start, ERR.TH.stop)]
    twist = np.zeros((6, 6))
    twist[:3, :3] = r.T @ a @ P[np.ix_(vt, vt)] @ a.T @ r
    twist[3:, 3:] = P[ERR.BG, ERR.BG] + np.eye(3) * cfg.imu.gyro_noise_std_rad_s**2
    return pose, twist


def bias_covariances(s: NavState) -> tuple[np.ndarray, np.ndarray]:
    """``(accel bias 3x3, gyro bias 3x3)`` covariance blocks."""
    return s.P[ERR.BA, ERR.BA].copy(), s.P[ERR.BG, ERR.BG].copy()
