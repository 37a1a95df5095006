"""Attitude error terms (paper §7.1; ROS-free).

The error quaternion is the rotation from the desired attitude to the current one, in body axes:
``q_e = q_nd* ⊗ q_nb`` (with our q_nb convention, DESIGN.md §4; the paper's eq. 95 is written for q^bn).
For ``q_nd`` = identity it is ``q_nb`` itself, and ``ė = ½ ω`` at small errors: a positive body rate
increases the error, so every law here is ``u = −K x``.

Error terms (3-vectors), selectable by name:

* ``qv`` — the vector part of the shortest rotation (eq. 103: ``q_e`` negated when ``w < 0``);
* ``log`` — ``2 log q_e``: the rotation vector (axis × angle, rad) of the shortest rotation; its norm is
  the error angle, so the command grows with the error (scaled by ½ to live on the same scale as ``qv``
  for small errors, so the same gains apply);
* ``roll_free`` — the vector part of the tilt-only error ``q_er = q_e ⊗ q_r*`` (eqs. 96-102) with
  ``q_r = [cos α/2, 0, 0, sin α/2]``, ``α/2 = atan(k/w)``: no roll component, for when roll is not
  controlled (the wheel holds the roll *rate*).
"""

from __future__ import annotations

import math

import numpy as np

from vtvl_common.quaternion import conj, log_rotvec, mul

__all__ = ["ERROR_TERMS", "error_quaternion", "shortest", "error_vector", "roll_free"]

ERROR_TERMS = ("qv", "log", "roll_free")


def shortest(q: np.ndarray) -> np.ndarray:
    """Eq. 103: the same rotation with a non-negative scalar part (≤ 180°)."""
    return q if q[0] >= 0.0 else -q


def error_quaternion(q_nb: np.ndarray, q_nd: np.ndarray) -> np.ndarray:
    """``q_e = q_nd* ⊗ q_nb``, shortest (eqs. 95, 103 in our convention)."""
    return shortest(mul(conj(np.asarray(q_nd, dtype=float)), np.asarray(q_nb, dtype=float)))


def roll_free(q_e: np.ndarray) -> np.ndarray:
    """Eqs. 96-102: the tilt part ``q_er`` of ``q_e = q_er ⊗ q_r`` (its z component is zero)."""
    w, _x, _y, k = q_e
    half = math.atan2(k, w)
    q_r = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    return shortest(mul(q_e, conj(q_r)))


def error_vector(q_nb: np.ndarray, q_nd: np.ndarray, term: str = "qv") -> np.ndarray:
    """The 3-vector error of ``term`` (:data:`ERROR_TERMS`)."""
    q_e = error_quaternion(q_nb, q_nd)
    if term == "qv":
        return q_e[1:].copy()
    if term == "log":
        return 0.5 * log_rotvec(q_e)
    if term == "roll_free":
        return roll_free(q_e)[1:].copy()
    raise ValueError(f"unknown error term {term!r}: choose from {ERROR_TERMS}")
