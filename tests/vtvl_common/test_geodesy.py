"""ENU <-> WGS-84 geodetic conversion (vtvl_common.geodesy) against closed-form geodesy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtvl_common.geodesy import enu_covariance, enu_to_geodetic, geodetic_to_enu, navsat_covariance

A = 6378137.0  # WGS-84 semi-major axis, m
F = 1.0 / 298.257223563  # WGS-84 flattening
E2 = F * (2.0 - F)  # first eccentricity squared

DEG = math.pi / 180.0


def _ecef(lat, lon, h):
    """Closed-form geodetic -> ECEF (independent of pymap3d)."""
    n = A / math.sqrt(1.0 - E2 * math.sin(lat) ** 2)
    return np.array(
        [
            (n + h) * math.cos(lat) * math.cos(lon),
            (n + h) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - E2) + h) * math.sin(lat),
        ]
    )


def _enu_ref(lat, lon, h, lat0, lon0, h0):
    """ENU of a geodetic point via ECEF difference and the standard ECEF -> ENU rotation."""
    d = _ecef(lat, lon, h) - _ecef(lat0, lon0, h0)
    sl, cl = math.sin(lat0), math.cos(lat0)
    so, co = math.sin(lon0), math.cos(lon0)
    r = np.array([[-so, co, 0.0], [-sl * co, -sl * so, cl], [cl * co, cl * so, sl]])
    return r @ d


SITES = [
    (0.0, 0.0, 0.0),
    (52.0 * DEG, 4.5 * DEG, 30.0),
    (-33.9 * DEG, 151.2 * DEG, 1200.0),
    (78.2 * DEG, -15.6 * DEG, 5.0),
]


@pytest.mark.parametrize("site", SITES)
def test_round_trip_below_1mm_over_kilometres(site):
    rng = np.random.default_rng(1)
    pts = rng.uniform([-3000.0, -3000.0, -50.0], [3000.0, 3000.0, 3000.0], size=(200, 3))
    lat, lon, h = enu_to_geodetic(pts, *site)
    back = geodetic_to_enu(lat, lon, h, *site)
    assert back.shape == pts.shape
    assert np.max(np.abs(back - pts)) < 1e-3
    # single point form returns floats and a (3,) vector
    la, lo, hh = enu_to_geodetic(pts[0], *site)
    assert isinstance(la, float) and isinstance(hh, float)
    np.testing.assert_allclose(geodetic_to_enu(la, lo, hh, *site), pts[0], atol=1e-3)


@pytest.mark.parametrize("site", SITES)
def test_geodetic_to_enu_matches_closed_form_ecef(site):
    rng = np.random.default_rng(2)
    lat0, lon0, h0 = site
    for _ in range(20):
        lat = lat0 + rng.uniform(-0.03, 0.03) * DEG
        lon = lon0 + rng.uniform(-0.03, 0.03) * DEG
        h = h0 + rng.uniform(-20.0, 2000.0)
        ref = _enu_ref(lat, lon, h, lat0, lon0, h0)
        np.testing.assert_allclose(geodetic_to_enu(lat, lon, h, *site), ref, atol=1e-6)


def test_one_metre_north_east_up_at_the_equator():
    lat, lon, h = enu_to_geodetic([0.0, 1.0, 0.0], 0.0, 0.0, 0.0)
    # meridian radius of curvature at the equator: M = a (1 - e^2) = 6335439 m -> 1 m = 1/110574 m of a degree
    m_eq = A * (1.0 - E2)
    assert lat / DEG == pytest.approx(1.0 / (m_eq * DEG), rel=1e-6)
    assert lat / DEG == pytest.approx(1.0 / 110574.0, rel=1e-5)  # "1 m north ~ 1/111 km of a degree"
    assert lon == pytest.approx(0.0, abs=1e-15)
    assert abs(h) < 1e-6  # the curvature drop d^2 / 2M = 79 nm is below the ECEF round-off here

    lat, lon, h = enu_to_geodetic([1.0, 0.0, 0.0], 0.0, 0.0, 0.0)
    assert lon == pytest.approx(1.0 / A, rel=1e-6)  # prime vertical radius = a at the equator
    assert lat == pytest.approx(0.0, abs=1e-15)

    lat, lon, h = enu_to_geodetic([0.0, 0.0, 1.0], 0.3, -1.2, 100.0)
    assert h == pytest.approx(101.0, abs=1e-9)  # 1 m up = 1 m of height
    assert lat == pytest.approx(0.3, abs=1e-14)
    assert lon == pytest.approx(-1.2, abs=1e-14)


def test_longitude_scale_at_latitude():
    lat0 = 52.0 * DEG
    n = A / math.sqrt(1.0 - E2 * math.sin(lat0) ** 2)
    _, lon, _ = enu_to_geodetic([10.0, 0.0, 0.0], lat0, 0.1, 0.0)
    assert lon - 0.1 == pytest.approx(10.0 / (n * math.cos(lat0)), rel=1e-6)


def test_tangent_plane_curvature_drop():
    # 3 km east on the horizontal plane is ~0.7 m above the ellipsoid (d^2 / 2R): the conversion is not a scale
    _, _, h = enu_to_geodetic([3000.0, 0.0, 0.0], 0.0, 0.0, 0.0)
    assert h == pytest.approx(3000.0**2 / (2.0 * A), rel=2e-3)  # prime vertical radius N = a
    _, _, h = enu_to_geodetic([0.0, 3000.0, 0.0], 0.0, 0.0, 0.0)
    assert h == pytest.approx(3000.0**2 / (2.0 * A * (1.0 - E2)), rel=2e-3)  # meridian radius M = a (1 - e^2)


def test_covariance_is_passed_through_in_enu():
    cov = np.array([[2.25, 0.1, 0.0], [0.1, 2.25, 0.0], [0.0, 0.0, 9.0]])
    msg = navsat_covariance(cov)
    assert msg == [2.25, 0.1, 0.0, 0.1, 2.25, 0.0, 0.0, 0.0, 9.0]
    np.testing.assert_array_equal(enu_covariance(msg), cov)
    with pytest.raises(ValueError):
        navsat_covariance(np.eye(2))
