"""Hamilton quaternions, scalar first ``[w, x, y, z]`` (DESIGN.md §4).

``q_nb`` rotates body vectors into the navigation frame: ``v_n = rotate(q_nb, v_b)``. All functions are
numba-compiled so the plant's inner loop can call them; they work on plain numpy arrays from Python too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "mul",
    "conj",
    "normalize",
    "rotate",
    "rotate_inv",
    "to_rotmat",
    "rotmat_elements",
    "from_axis_angle",
    "exp_rotvec",
    "log_rotvec",
    "tilt_angle",
    "skew",
    "IDENTITY",
]

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@njit(cache=True)
def mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q``."""
    pw, px, py, pz = p[0], p[1], p[2], p[3]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    out = np.empty(4)
    out[0] = pw * qw - px * qx - py * qy - pz * qz
    out[1] = pw * qx + px * qw + py * qz - pz * qy
    out[2] = pw * qy - px * qz + py * qw + pz * qx
    out[3] = pw * qz + px * qy - py * qx + pz * qw
    return out


@njit(cache=True)
def conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


@njit(cache=True)
def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternion with non-negative scalar part is *not* enforced; only the norm is fixed."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q / n


@njit(cache=True, inline="always")
def rotmat_elements(w: float, x: float, y: float, z: float) -> tuple:
    """The nine elements ``(r00, r01, r02, r10, ..., r22)`` of ``R_nb`` for a unit ``q_nb`` — allocation-free,
    for the plant's inner loop; :func:`to_rotmat` is the array form."""
    return (
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )


@njit(cache=True)
def to_rotmat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix ``R_nb`` of a unit quaternion ``q_nb`` (``v_n = R_nb @ v_b``)."""
    e = rotmat_elements(q[0], q[1], q[2], q[3])
    r = np.empty((3, 3))
    r[0, 0], r[0, 1], r[0, 2] = e[0], e[1], e[2]
    r[1, 0], r[1, 1], r[1, 2] = e[3], e[4], e[5]
    r[2, 0], r[2, 1], r[2, 2] = e[6], e[7], e[8]
    return r


@njit(cache=True)
def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q) @ v``: a body vector expressed in n for ``q = q_nb``."""
    return to_rotmat(q) @ v


@njit(cache=True)
def rotate_inv(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q).T @ v``: an n vector expressed in the body frame for ``q = q_nb``."""
    return to_rotmat(q).T @ v


@njit(cache=True)
def from_axis_angle(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Quaternion of a rotation by ``angle_rad`` about ``axis`` (normalised here)."""
    n = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    s = math.sin(0.5 * angle_rad) / n
    return np.array([math.cos(0.5 * angle_rad), axis[0] * s, axis[1] * s, axis[2] * s])


@njit(cache=True)
def exp_rotvec(phi: np.ndarray) -> np.ndarray:
    """``exp(phi / 2)``: the unit quaternion of rotation vector ``phi`` (rad); exact, no small-angle error."""
    a = math.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    if a < 1e-8:
        # sin(a/2)/a = 1/2 - a^2/48 + ...
        k = 0.5 - a * a / 48.0
        c = 1.0 - a * a / 8.0
    else:
        k = math.sin(0.5 * a) / a
        c = math.cos(0.5 * a)
    return np.array([c, phi[0] * k, phi[1] * k, phi[2] * k])


@njit(cache=True)
def log_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of a unit quaternion, the shorter of ``q`` and ``-q``."""
    w = q[0]
    v = q[1:4].copy()
    if w < 0.0:
        w = -w
        v = -v
    s = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    if s < 1e-12:
        return 2.0 * v / max(w, 1e-300)
    return v * (2.0 * math.atan2(s, w) / s)


@njit(cache=True)
def tilt_angle(q: np.ndarray) -> float:
    """Angle (rad, 0..pi) between the body z axis (nose) and the navigation z axis (up)."""
    c = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
    return math.acos(min(1.0, max(-1.0, c)))


@njit(cache=True)
def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix of eq. 1: ``skew(a) @ b == cross(a, b)``."""
    out = np.zeros((3, 3))
    out[0, 1] = -a[2]
    out[0, 2] = a[1]
    out[1, 0] = a[2]
    out[1, 2] = -a[0]
    out[2, 0] = -a[1]
    out[2, 1] = a[0]
    return out


def shortest_arc(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit quaternion of the shortest rotation taking unit vector ``u`` onto unit vector ``v``."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    c = float(np.dot(u, v))
    if c < -1.0 + 1e-12:  # antiparallel: any perpendicular axis
        axis = np.cross(u, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(u, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return np.array([0.0, *axis])
    return normalize(np.array([1.0 + c, *np.cross(u, v)]))
