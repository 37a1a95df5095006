"""ISA model against the published ISO 2533 / ICAO table (geopotential altitude) and hydrostatics."""

from __future__ import annotations

import math

import pytest

from vtvl_common.atmosphere import G0_M_S2, isa, isa_pressure

P0 = 101325.0
T0 = 288.15

# ICAO / ISO 2533 standard atmosphere table, geopotential altitude H (m):
# T (K), p (Pa), rho (kg/m^3), a (m/s), mu (Pa s)
ISA_TABLE = [
    (0.0, 288.15, 101325.0, 1.2250, 340.294, 1.7894e-5),
    (1000.0, 281.65, 89874.6, 1.1117, 336.434, 1.7579e-5),
    (5000.0, 255.65, 54019.9, 0.73612, 320.529, 1.6282e-5),
    (11000.0, 216.65, 22632.1, 0.36392, 295.070, 1.4216e-5),
    (20000.0, 216.65, 5474.89, 0.088035, 295.070, 1.4216e-5),
]


@pytest.mark.parametrize(("h", "t_ref", "p_ref", "rho_ref", "a_ref", "mu_ref"), ISA_TABLE)
def test_isa_table(h, t_ref, p_ref, rho_ref, a_ref, mu_ref):
    t, p, rho, a, mu = isa(h, P0, T0)
    assert t == pytest.approx(t_ref, abs=0.01)
    assert p == pytest.approx(p_ref, rel=2e-5)
    assert rho == pytest.approx(rho_ref, rel=2e-4)
    assert a == pytest.approx(a_ref, abs=0.002)
    assert mu == pytest.approx(mu_ref, rel=2e-4)


@pytest.mark.parametrize("h", [-300.0, 0.0, 250.0, 1500.0, 4000.0, 10990.0, 11010.0, 15000.0])
def test_hydrostatic_balance(h):
    """dp/dh = -rho g0 (geopotential altitude), by central differences."""
    dh = 1.0
    dpdh = (isa_pressure(h + dh, P0, T0) - isa_pressure(h - dh, P0, T0)) / (2 * dh)
    rho = isa(h, P0, T0)[2]
    assert dpdh == pytest.approx(-rho * G0_M_S2, rel=1e-6)


def test_continuous_at_tropopause():
    below = isa(11000.0 - 1e-6, P0, T0)
    above = isa(11000.0 + 1e-6, P0, T0)
    for x, y in zip(below, above):
        assert x == pytest.approx(y, rel=1e-8)


def test_non_standard_sea_level():
    """Ideal gas law holds and p(0) = p0, T(0) = T0 for a non-standard day."""
    t, p, rho, a, _ = isa(0.0, 99000.0, 303.15)
    assert (t, p) == (303.15, 99000.0)
    assert rho == pytest.approx(99000.0 / (287.05287 * 303.15), rel=1e-12)
    assert a == pytest.approx(math.sqrt(1.4 * 287.05287 * 303.15), rel=1e-12)
    # hotter day: thinner air at the same pressure altitude
    assert isa(1000.0, P0, 303.15)[2] < isa(1000.0, P0, T0)[2]
