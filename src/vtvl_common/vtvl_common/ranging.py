"""Slant range from a body-fixed sensor to the flat ground (the rangefinder's geometry, shared by the plant's
sensor model and the filters' measurement model, as :mod:`vtvl_common.atmosphere` is for the barometer)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.quaternion import to_rotmat

__all__ = ["slant_range", "range_kernel", "BEAM_DOWN_B"]

BEAM_DOWN_B = np.array([0.0, 0.0, -1.0])
"""The rangefinder's beam in body axes: along the centre line, toward the tail."""
BEAM_DOWN_B.flags.writeable = False


@njit(cache=True)
def range_kernel(p_n, q_nb, lever_b, beam_b):
    """``(ρ, cos θ, ∂ρ/∂δp_z, ∂ρ/∂δθ (3,))`` for contiguous float64 inputs (:func:`slant_range`; the derivatives
    are those of ``vtvl_nav.measurements.range_model``, zero when the beam does not point down)."""
    R = to_rotmat(q_nb)
    rr = R @ lever_b
    rd = R @ beam_b
    h = p_n[2] + rr[2]
    c = -rd[2]
    dth = np.zeros(3)
    if not c > 0.0:
        return math.inf, c, 0.0, dth
    rho = h / c
    # (R a) x e_z = (a_y, -a_x, 0) for a = R r, R d
    dth[0] = rr[1] / c + h * rd[1] / (c * c)
    dth[1] = -rr[0] / c - h * rd[0] / (c * c)
    return rho, c, 1.0 / c, dth


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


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
    rho, c, _dz, _dth = range_kernel(_f64(p_n), _f64(q_nb), _f64(lever_b), _f64(beam_b))
    return float(rho), float(c)
