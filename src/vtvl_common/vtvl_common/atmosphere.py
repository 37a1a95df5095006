"""International Standard Atmosphere: troposphere and lower stratosphere (docs/aero.md, "Atmosphere").

Layers (geopotential altitude ``h`` above sea level, ISO 2533 / US Standard Atmosphere 1976):

* troposphere, ``h < 11 000 m``: ``T = T0 + L h`` with lapse rate ``L = -6.5 K/km`` and
  ``p = p0 (T / T0)^(-g0 / (R L))`` (the form of the paper's barometer model, eq. 86);
* lower stratosphere, ``h >= 11 000 m``: isothermal, ``T = T11``, ``p = p11 exp(-g0 (h - 11 000) / (R T11))``.
  The isothermal layer is defined up to 20 km; above that it is continued (the vehicle never gets there).

Density ``rho = p / (R T)`` (ideal gas), speed of sound ``a = sqrt(gamma R T)``, dynamic viscosity from
Sutherland's law ``mu = beta T^1.5 / (T + S)``. ``T0`` and ``p0`` are the sea-level values (ISA 288.15 K,
101 325 Pa); a non-standard ``T0`` shifts the whole profile (the tropopause stays at 11 km geopotential).

All functions are numba-compiled scalars (the plant calls them from its RK4 loop).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "G0_M_S2",
    "R_AIR_J_KG_K",
    "GAMMA_AIR",
    "LAPSE_TROPOSPHERE_K_M",
    "H_TROPOPAUSE_M",
    "SUTHERLAND_BETA",
    "SUTHERLAND_S_K",
    "isa",
    "isa_pressure",
    "isa_temperature",
]

G0_M_S2 = 9.80665  # standard gravity
R_AIR_J_KG_K = 287.05287  # specific gas constant of dry air, R* / M = 8.31432 / 0.0289644
GAMMA_AIR = 1.4  # ratio of specific heats
LAPSE_TROPOSPHERE_K_M = -0.0065  # dT/dh in the troposphere
H_TROPOPAUSE_M = 11000.0  # geopotential altitude of the tropopause
SUTHERLAND_BETA = 1.458e-6  # kg / (m s K^0.5)
SUTHERLAND_S_K = 110.4  # Sutherland's constant

_EXP_TROPO = -G0_M_S2 / (R_AIR_J_KG_K * LAPSE_TROPOSPHERE_K_M)  # 5.25588


@njit(cache=True)
def isa_temperature(h_m: float, sea_level_temperature_k: float) -> float:
    """ISA static temperature.

    Parameters
    ----------
    h_m : float
        Geopotential altitude above sea level, m.
    sea_level_temperature_k : float
        Temperature at h = 0, K.

    Returns
    -------
    float
        Temperature, K.
    """
    if h_m < H_TROPOPAUSE_M:
        return sea_level_temperature_k + LAPSE_TROPOSPHERE_K_M * h_m
    return sea_level_temperature_k + LAPSE_TROPOSPHERE_K_M * H_TROPOPAUSE_M


@njit(cache=True)
def isa_pressure(h_m: float, sea_level_pressure_pa: float, sea_level_temperature_k: float) -> float:
    """ISA static pressure (eq. 86 form in the troposphere, isothermal above 11 km).

    Parameters
    ----------
    h_m : float
        Geopotential altitude above sea level, m.
    sea_level_pressure_pa : float
        Pressure at h = 0, Pa.
    sea_level_temperature_k : float
        Temperature at h = 0, K.

    Returns
    -------
    float
        Pressure, Pa.
    """
    t0 = sea_level_temperature_k
    if h_m < H_TROPOPAUSE_M:
        return sea_level_pressure_pa * ((t0 + LAPSE_TROPOSPHERE_K_M * h_m) / t0) ** _EXP_TROPO
    t11 = t0 + LAPSE_TROPOSPHERE_K_M * H_TROPOPAUSE_M
    p11 = sea_level_pressure_pa * (t11 / t0) ** _EXP_TROPO
    return p11 * math.exp(-G0_M_S2 * (h_m - H_TROPOPAUSE_M) / (R_AIR_J_KG_K * t11))


@njit(cache=True)
def isa(h_m: float, sea_level_pressure_pa: float, sea_level_temperature_k: float):
    """ISA state at a geopotential altitude.

    Parameters
    ----------
    h_m : float
        Geopotential altitude above sea level, m (pad altitude + height above the pad).
    sea_level_pressure_pa : float
        Pressure at h = 0, Pa.
    sea_level_temperature_k : float
        Temperature at h = 0, K.

    Returns
    -------
    T_K : float
        Static temperature, K.
    p_Pa : float
        Static pressure, Pa.
    rho_kg_m3 : float
        Density, kg/m^3.
    a_m_s : float
        Speed of sound, m/s.
    mu_Pa_s : float
        Dynamic viscosity (Sutherland), Pa s.
    """
    t = isa_temperature(h_m, sea_level_temperature_k)
    p = isa_pressure(h_m, sea_level_pressure_pa, sea_level_temperature_k)
    rho = p / (R_AIR_J_KG_K * t)
    a = math.sqrt(GAMMA_AIR * R_AIR_J_KG_K * t)
    mu = SUTHERLAND_BETA * t * math.sqrt(t) / (t + SUTHERLAND_S_K)
    return t, p, rho, a, mu
