"""Slant range from a body-fixed sensor to the flat ground (the rangefinder's geometry, shared by the plant's
sensor model and the filters' measurement model, as :mod:`vtvl_common.atmosphere` is for the barometer)."""

from __future__ import annotations

import math

import numpy as np

from vtvl_common.quaternion import to_rotmat

__all__ = ["slant_range", "BEAM_DOWN_B"]

BEAM_DOWN_B = np.array([0.0, 0.0, -1.0])
"""The rangefinder's beam in body axes: along the centre line, toward the tail."""
BEAM_DOWN_B.flags.writeable = False


def slant_range(p_n: np.ndarray, q_nb: np.ndarray, lever_b: np.ndarray, beam_b: np.ndarray) -> tuple[float, float]:
    """True slant range from a body-fixed sensor to the ground plane z = 0 along its beam.

    Parameters
    ----------
    p_n : np.ndarray, shape (3,)
        Position of the body origin (the centre of mass), m, n.
    q_nb : np.ndarray, shape (4,)
        Attitude, body -> n.
    lever_b : np.ndarray, shape (3,)
        Sensor position relative to the body origin, m, body.
    beam_b : np.ndarray, shape (3,)
        Unit beam direction, body.

    Returns
    -------
    range_m : float
        ``h_s / cos θ``: the sensor's height ``h_s = p_z + (R r)_z`` over the cosine ``cos θ = -(R d)_z`` of the
        beam's angle from the downward vertical (``+inf`` when the beam does not point down).
    cos_incidence : float
        ``cos θ``.
    """
    R = to_rotmat(np.ascontiguousarray(q_nb, dtype=np.float64))
    h = float(p_n[2]) + float(R[2] @ np.asarray(lever_b, dtype=np.float64))
    c = -float(R[2] @ np.asarray(beam_b, dtype=np.float64))
    return (h / c if c > 0.0 else math.inf), c
