"""GNSS fix (geodetic, as /gnss/fix carries it) to the navigation-frame sample the filters use (ROS-free)."""

from __future__ import annotations

import numpy as np

from vtvl_common.geodesy import geodetic_to_enu
from vtvl_nav.config import NavSiteConfig
from vtvl_nav.interface import GnssSample

NS = 1_000_000_000


def gnss_sample(
    t_ns: int,
    lat_rad: float,
    lon_rad: float,
    alt_m: float,
    p_cov_enu: np.ndarray,
    v_n: np.ndarray,
    v_cov: np.ndarray,
    site: NavSiteConfig,
) -> GnssSample:
    """A :class:`GnssSample` in ENU at the pad (``site`` latitude, longitude and altitude)."""
    p_n = np.asarray(
        geodetic_to_enu(lat_rad, lon_rad, alt_m, site.latitude_rad, site.pad_longitude_rad, site.pad_altitude_m),
        dtype=float,
    )
    return GnssSample(
        t_ns / NS, p_n, np.asarray(p_cov_enu, dtype=float), np.asarray(v_n, dtype=float), np.asarray(v_cov, dtype=float)
    )
