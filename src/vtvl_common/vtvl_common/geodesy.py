"""Pad-local ENU <-> WGS-84 geodetic conversion for the GNSS messages (ROS-free).

The navigation frame n is a local tangent plane (east, north, up) with its origin at the pad (DESIGN.md §4).
A GNSS receiver reports WGS-84 geodetic coordinates (``sensor_msgs/NavSatFix``: latitude, longitude in
degrees, ellipsoidal height in m); these functions convert between the two exactly (through ECEF, with the
`pymap3d <https://github.com/geospace-code/pymap3d>`_ library), in radians. Over the few hundred metres of a
model-rocket flight the tangent plane and the ellipsoid differ by ``d² / (2R)`` (0.8 mm at 100 m, 0.8 m at
3.2 km), which is why a flat-earth simulation must convert exactly rather than scale by degrees per metre.

Covariance: ``NavSatFix.position_covariance`` is defined (ROS message documentation) in m² in the east,
north, up axes of the tangent plane through the *reported* position, row-major. That plane is tilted from
the pad's plane by ``d / R`` (1.6e-4 rad at 1 km), so an ENU covariance of the navigation frame goes into
the message unchanged (:func:`navsat_covariance` / :func:`enu_covariance`): no conversion.

Heights: ``h`` is the height above the WGS-84 ellipsoid. The simulation's pad altitude
(``atmosphere.pad_altitude_m``) is a geopotential altitude above mean sea level; using it as ``h0`` ignores
the geoid undulation (tens of metres, a constant offset irrelevant to a pad-relative simulation).
"""

from __future__ import annotations

import numpy as np
import pymap3d

__all__ = ["WGS84", "enu_to_geodetic", "geodetic_to_enu", "navsat_covariance", "enu_covariance"]

WGS84 = pymap3d.Ellipsoid.from_name("wgs84")
"""The WGS-84 ellipsoid (semi-major axis 6378137 m, flattening 1/298.257223563)."""


def enu_to_geodetic(
    p_enu: np.ndarray, lat0_rad: float, lon0_rad: float, h0_m: float
) -> tuple[np.ndarray | float, np.ndarray | float, np.ndarray | float]:
    """Geodetic coordinates of a point given in the pad's ENU frame.

    Parameters
    ----------
    p_enu : array_like, shape (3,) or (N, 3)
        Position(s) east, north, up of the origin, m, in the local tangent plane at the origin.
    lat0_rad, lon0_rad : float
        Geodetic latitude and longitude of the origin (the pad), rad (WGS-84).
    h0_m : float
        Ellipsoidal height of the origin, m.

    Returns
    -------
    lat_rad, lon_rad, h_m : float or np.ndarray, shape (N,)
        Geodetic latitude, longitude (rad) and ellipsoidal height (m) of the point(s); floats for a single
        point.
    """
    p = np.asarray(p_enu, dtype=np.float64)
    if p.shape[-1] != 3:
        raise ValueError("p_enu must have shape (3,) or (N, 3)")
    lat, lon, h = pymap3d.enu2geodetic(p[..., 0], p[..., 1], p[..., 2], lat0_rad, lon0_rad, h0_m, ell=WGS84, deg=False)
    if p.ndim == 1:
        return float(lat), float(lon), float(h)
    return np.asarray(lat), np.asarray(lon), np.asarray(h)


def geodetic_to_enu(lat_rad, lon_rad, h_m, lat0_rad: float, lon0_rad: float, h0_m: float) -> np.ndarray:
    """Position in the pad's ENU frame of a point given in geodetic coordinates.

    Parameters
    ----------
    lat_rad, lon_rad : float or array_like, shape (N,)
        Geodetic latitude and longitude of the point(s), rad (WGS-84).
    h_m : float or array_like, shape (N,)
        Ellipsoidal height of the point(s), m.
    lat0_rad, lon0_rad : float
        Geodetic latitude and longitude of the origin (the pad), rad.
    h0_m : float
        Ellipsoidal height of the origin, m.

    Returns
    -------
    np.ndarray, shape (3,) or (N, 3)
        East, north, up of the origin, m.
    """
    e, n, u = pymap3d.geodetic2enu(
        np.asarray(lat_rad, dtype=np.float64),
        np.asarray(lon_rad, dtype=np.float64),
        np.asarray(h_m, dtype=np.float64),
        lat0_rad,
        lon0_rad,
        h0_m,
        ell=WGS84,
        deg=False,
    )
    return np.stack([np.asarray(e), np.asarray(n), np.asarray(u)], axis=-1).astype(np.float64)


def navsat_covariance(cov_enu: np.ndarray) -> list[float]:
    """``NavSatFix.position_covariance`` (9 floats, row-major, m², ENU) from a 3x3 ENU covariance (m²).

    No frame conversion: the message's covariance is in ENU axes (see the module docstring). The matrix is
    symmetrised, so round-off asymmetry never reaches the message.
    """
    c = np.asarray(cov_enu, dtype=np.float64)
    if c.shape != (3, 3):
        raise ValueError("cov_enu must be 3x3")
    return [float(x) for x in (0.5 * (c + c.T)).reshape(9)]


def enu_covariance(position_covariance) -> np.ndarray:
    """3x3 ENU covariance (m²) from ``NavSatFix.position_covariance`` (9 floats, row-major, m²)."""
    c = np.asarray(position_covariance, dtype=np.float64)
    if c.size != 9:
        raise ValueError("position_covariance must have 9 elements")
    return c.reshape(3, 3).copy()
