"""From a :class:`~vtvl_nav.interface.NavState` to the covariance blocks the ROS messages carry (ROS-free)."""

from __future__ import annotations

import numpy as np

from vtvl_common.quaternion import to_rotmat
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import ERR, NavState

__all__ = ["odom_covariances", "bias_covariances"]


def odom_covariances(s: NavState, cfg: NavConfig) -> tuple[np.ndarray, np.ndarray]:
    """``(pose 6x6, twist 6x6)`` for nav_msgs/Odometry.

    Pose: (position in world, rotation error in world) from P. Twist, in ``base_link`` as Odometry defines
    it: the body-frame velocity ``R_bn P_vv R_nb`` and the rate uncertainty (gyro noise plus gyro-bias
    variance) — rows of the velocity/rate cross terms are left zero.
    """
    P = s.P
    pose = np.zeros((6, 6))
    pose[:3, :3] = P[ERR.P, ERR.P]
    pose[:3, 3:] = P[ERR.P, ERR.TH]
    pose[3:, :3] = P[ERR.TH, ERR.P]
    pose[3:, 3:] = P[ERR.TH, ERR.TH]
    r = to_rotmat(np.asarray(s.q_nb, dtype=float))
    twist = np.zeros((6, 6))
    twist[:3, :3] = r.T @ P[ERR.V, ERR.V] @ r
    twist[3:, 3:] = P[ERR.BG, ERR.BG] + np.eye(3) * cfg.imu.gyro_noise_std_rad_s**2
    return pose, twist


def bias_covariances(s: NavState) -> tuple[np.ndarray, np.ndarray]:
    """``(accel bias 3x3, gyro bias 3x3)`` covariance blocks."""
    return s.P[ERR.BA, ERR.BA].copy(), s.P[ERR.BG, ERR.BG].copy()
