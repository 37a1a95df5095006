"""Earth rotation and gravity constants of the flat-earth navigation frame (ENU at the pad)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["EARTH_RATE_RAD_S", "G0_M_S2", "earth_rate_n"]

G0_M_S2 = 9.80665
"""Standard gravity, m/s^2 (DESIGN.md §4: g downward along -z of the navigation frame)."""

EARTH_RATE_RAD_S = 7.2921159e-5
"""Sidereal rotation rate of the earth (WGS-84), rad/s."""


def earth_rate_n(latitude_rad: float) -> np.ndarray:
    """Earth rotation rate ``[ω^n]^{ie}`` in the navigation frame (ENU), eq. 84 generalised.

    Parameters
    ----------
    latitude_rad : float
        Geodetic latitude of the pad, rad (north positive).

    Returns
    -------
    np.ndarray, shape (3,)
        ``Ω [0, cos φ, sin φ]`` rad/s in ENU (east, north, up), ``Ω = 7.2921159e-5`` rad/s. The paper's
        eq. 84 uses the polar approximation ``[0, 0, 7.29e-5]`` (``φ = 90°``).
    """
    return EARTH_RATE_RAD_S * np.array([0.0, math.cos(latitude_rad), math.sin(latitude_rad)])
