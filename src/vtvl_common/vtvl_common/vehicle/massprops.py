"""Variable mass properties of the vehicle: dry airframe plus the motors (casing + remaining propellant).

Model (docs/physics.md, "Mass properties"):

* The dry airframe (with avionics, gimbal, reaction wheel and legs) has mass ``m_d``, centre of mass
  ``z_d`` (m from the tail) and inertia ``I_dt`` (transverse, about its own CG) and ``I_da`` (axial).
* Each motor is a solid homogeneous cylinder of the .eng diameter ``d`` and length ``L``, its aft end at
  ``z_aft`` from the tail, so its centre is at ``z_aft + L/2``. Its mass is the casing mass plus the
  remaining propellant; the propellant burns in proportion to the delivered impulse,
  ``m_p(t) = m_p0 (1 - I(t)/I_total)``.
* Combined CG ``z_cg = sum(m_i z_i) / sum(m_i)``; transverse inertia by the parallel-axis theorem,
  ``I_t = sum(I_ti + m_i (z_i - z_cg)^2)`` with ``I_ti = m_i (3 r^2 + L^2)/12`` for a cylinder; axial
  ``I_a = sum(I_ai)`` with ``I_ai = m_i r^2 / 2`` (all CGs on the centre line, so the tensor is diagonal,
  ``diag(I_t, I_t, I_a)`` in body axes).

The hot-path function :func:`mass_properties` is numba-compiled and reads a float64 parameter array whose
layout is given by the ``MP_*`` / ``MOT_*`` index constants below (built by :func:`massprops_params`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .config import AirframeConfig

__all__ = [
    "MP_DRY_MASS",
    "MP_DRY_CG",
    "MP_DRY_IT",
    "MP_DRY_IA",
    "MP_ASCENT",
    "MP_LANDING",
    "MOT_PRESENT",
    "MOT_CASING_KG",
    "MOT_PROP_KG",
    "MOT_TOTAL_IMPULSE_NS",
    "MOT_RADIUS_M",
    "MOT_LENGTH_M",
    "MOT_AFT_M",
    "MP_SIZE",
    "massprops_params",
    "mass_properties",
]

# --- layout of the mass-properties parameter array -----------------------------------------------------
MP_DRY_MASS = 0  # kg
MP_DRY_CG = 1  # m from tail
MP_DRY_IT = 2  # kg m^2, transverse about dry CG
MP_DRY_IA = 3  # kg m^2, axial
MP_ASCENT = 4  # offset of the ascent-motor block
MOT_PRESENT = 0  # 1.0 if the motor is carried
MOT_CASING_KG = 1
MOT_PROP_KG = 2
MOT_TOTAL_IMPULSE_NS = 3
MOT_RADIUS_M = 4
MOT_LENGTH_M = 5
MOT_AFT_M = 6  # nozzle (aft) end, m from tail
MOT_SIZE = 7
MP_LANDING = MP_ASCENT + MOT_SIZE  # offset of the landing-motor block
MP_SIZE = MP_LANDING + MOT_SIZE


def _motor_block(out: np.ndarray, off: int, motor, aft_end_from_tail_m: float) -> None:
    if motor is None:
        out[off + MOT_PRESENT] = 0.0
        out[off + MOT_TOTAL_IMPULSE_NS] = 1.0  # avoids 0/0; the block is ignored
        return
    out[off + MOT_PRESENT] = 1.0
    out[off + MOT_CASING_KG] = motor.casing_mass_kg
    out[off + MOT_PROP_KG] = motor.propellant_mass_kg
    out[off + MOT_TOTAL_IMPULSE_NS] = max(motor.total_impulse_ns, 1e-12)
    out[off + MOT_RADIUS_M] = 0.5 * motor.diameter_m
    out[off + MOT_LENGTH_M] = motor.length_m
    out[off + MOT_AFT_M] = aft_end_from_tail_m


def massprops_params(
    airframe: AirframeConfig,
    ascent,
    ascent_aft_end_from_tail_m: float,
    landing,
    landing_aft_end_from_tail_m: float,
) -> np.ndarray:
    """Build the float64 parameter array of :func:`mass_properties`.

    Parameters
    ----------
    airframe : AirframeConfig
        Dry mass (kg), dry CG (m from tail) and dry inertias (kg m^2).
    ascent, landing : EngMotor or None
        Motors (diameter, length, casing and propellant mass, total impulse from the .eng file); ``None``
        when the motor is not carried.
    ascent_aft_end_from_tail_m, landing_aft_end_from_tail_m : float
        Position of each motor's aft (nozzle) end, m from the tail, toward the nose.

    Returns
    -------
    np.ndarray, shape (MP_SIZE,)
    """
    out = np.zeros(MP_SIZE)
    out[MP_DRY_MASS] = airframe.dry_mass_kg
    out[MP_DRY_CG] = airframe.dry_cg_from_tail_m
    out[MP_DRY_IT] = airframe.dry_inertia_transverse_kg_m2
    out[MP_DRY_IA] = airframe.dry_inertia_axial_kg_m2
    _motor_block(out, MP_ASCENT, ascent, ascent_aft_end_from_tail_m)
    _motor_block(out, MP_LANDING, landing, landing_aft_end_from_tail_m)
    return out


@njit(cache=True)
def _motor_mass(impulse_ns: float, mp: np.ndarray, off: int):
    """Mass (kg) and centre (m from tail) of one motor; zero mass if not carried."""
    if mp[off + MOT_PRESENT] == 0.0:
        return 0.0, 0.0
    frac = 1.0 - impulse_ns / mp[off + MOT_TOTAL_IMPULSE_NS]
    frac = min(1.0, max(0.0, frac))
    return mp[off + MOT_CASING_KG] + mp[off + MOT_PROP_KG] * frac, mp[off + MOT_AFT_M] + 0.5 * mp[off + MOT_LENGTH_M]


@njit(cache=True)
def _cyl_transverse(mass_kg: float, dz_m: float, mp: np.ndarray, off: int) -> float:
    """Transverse inertia of a solid cylinder about an axis through a point ``dz_m`` from its centre."""
    r = mp[off + MOT_RADIUS_M]
    ln = mp[off + MOT_LENGTH_M]
    return mass_kg * ((3.0 * r * r + ln * ln) / 12.0 + dz_m * dz_m)


@njit(cache=True)
def mass_properties(impulse_ascent_ns: float, impulse_landing_ns: float, mp: np.ndarray):
    """Mass, centre of mass and inertia of the vehicle for given delivered motor impulses.

    Parameters
    ----------
    impulse_ascent_ns, impulse_landing_ns : float
        Impulse each motor has delivered so far, N*s (0 before ignition, the total after burnout).
    mp : np.ndarray, shape (MP_SIZE,)
        Parameters from :func:`massprops_params`.

    Returns
    -------
    mass_kg : float
    cg_from_tail_m : float
        Centre of mass, m from the tail along the centre line.
    inertia_transverse_kg_m2 : float
        ``I_xx = I_yy`` about the current CG, body axes.
    inertia_axial_kg_m2 : float
        ``I_zz``.
    """
    m_d = mp[MP_DRY_MASS]
    ma, za = _motor_mass(impulse_ascent_ns, mp, MP_ASCENT)
    ml, zl = _motor_mass(impulse_landing_ns, mp, MP_LANDING)
    m = m_d + ma + ml
    cg = (m_d * mp[MP_DRY_CG] + ma * za + ml * zl) / m
    dz = mp[MP_DRY_CG] - cg
    it = mp[MP_DRY_IT] + m_d * dz * dz + _cyl_transverse(ma, za - cg, mp, MP_ASCENT)
    it += _cyl_transverse(ml, zl - cg, mp, MP_LANDING)
    r_a = mp[MP_ASCENT + MOT_RADIUS_M]
    r_l = mp[MP_LANDING + MOT_RADIUS_M]
    ia = mp[MP_DRY_IA] + 0.5 * ma * r_a * r_a + 0.5 * ml * r_l * r_l
    return m, cg, it, ia
