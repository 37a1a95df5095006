"""Aerodynamic forces and moments of the finless body tube + nose cone, 0..180 deg angle of attack.

OpenRocket / Barrowman-style model after the paper's Appendix A.1 (eqs. 110-125), generalised so that it
is physically defensible and continuous over the whole angle-of-attack range (the vehicle descends
tail-first before the landing burn). The full derivation, the numbers for the reference vehicle and the
deviations from the paper are in ``docs/aero.md``. Summary, with ``v`` the airspeed (velocity of the
vehicle relative to the air, body axes), ``v_lat = (v_x, v_y)``, ``alpha = atan2(|v_lat|, v_z)`` in
``[0, pi]`` and ``q = rho |v|^2 / 2``:

* **Potential-flow (slender-body) lift of the leading end** (eq. 110, second term, generalised):
  ``F_lat = -rho S |v_z| w_lat`` with ``S`` the area the leading end grows to and ``w_lat`` the lateral
  airspeed at the leading end's centre of pressure (including ``omega x r``, which gives the linear pitch
  damping). For ``alpha -> 0`` this is Barrowman's ``C_N = 2 (S / A_ref) sin(alpha) cos(alpha)`` at the
  nose-cone CP ``x = (l A - V) / A`` from the tip; for flow from the tail (``v_z < 0``) the flat base is
  the leading face and the force acts at the tail (scaled by ``base_lift_factor``). The trailing end
  (base wake nose-first, closing nose tail-first) carries no potential lift (separated flow), as in
  Barrowman. The force vanishes at 90 deg, so the switch of the leading end is continuous.
* **Body lift / crossflow drag** (eq. 110, first term, ``K = 1.1``) applied strip-wise:
  ``dF = -rho/2 K d(z) |u(z)| u(z) dz`` with the local crossflow ``u(z) = v_lat + omega x (z - z_cg) e_z``.
  With ``omega = 0`` this is exactly ``C_N = K (A_plan / A_ref) sin^2(alpha)`` at the planform centroid;
  with ``v = 0`` it is OpenRocket's body pitch-damping moment ``0.275 d (z_cg^4 + (L - z_cg)^4) (omega/v)^2``
  (eqs. 114-115 without the x3 tuning factor). It is always dissipative.
* **Axial force** ``F_z = -q A_ref C_A``, ``C_A = m(alpha) C_D0`` with OpenRocket's axial multiplier
  ``m`` (1 at 0 deg, 1.3 at 17 deg, 0 at 90 deg, smooth). Nose-first ``C_D0`` = skin friction
  (eqs. 119-121, ISA viscosity) + base drag (eq. 117) + nose pressure drag (eq. 118). Tail-first
  (``alpha > 90 deg``) ``C_A`` changes sign and ``C_D0`` becomes: skin friction + stagnation drag of the
  flat base (now the leading face) + base drag of the closing nose (boattail factor).

Moments are about the current centre of mass at ``cg_from_tail_m``; roll coefficients are zero (eq. 122).
The hot path :func:`aero_forces_moments` is a numba scalar function reading the float64 array built by
:func:`aero_params` (layout: the ``AP_*`` index constants).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .config import AirframeConfig

__all__ = [
    "AP_A_REF",
    "AP_D_REF",
    "AP_L_TOTAL",
    "AP_L_BODY",
    "AP_L_NOSE",
    "AP_S_BASE",
    "AP_X_NOSE_CP",
    "AP_A_PLAN",
    "AP_X_PLAN",
    "AP_BASE_LIFT",
    "AP_FRICTION_AREA",
    "AP_REL_ROUGHNESS",
    "AP_CD_NOSE_PRESSURE",
    "AP_TRAIL_BOATTAIL",
    "AP_N_STATIONS",
    "AP_HEADER",
    "BODY_LIFT_K",
    "N_STATIONS_BODY",
    "N_STATIONS_NOSE",
    "nose_profile",
    "aero_params",
    "aero_forces_moments",
    "axial_force_coefficient",
    "axial_multiplier",
    "skin_friction_cd",
    "normal_force_coefficient",
    "cp_from_tail_m",
    "pitching_moment_coefficient",
    "drag_coefficient",
]

# --- layout of the aerodynamic parameter array -------------------------------------------------------------
AP_A_REF = 0  # reference area pi d^2 / 4, m^2
AP_D_REF = 1  # reference length = body diameter, m
AP_L_TOTAL = 2  # body + nose length, m
AP_L_BODY = 3  # body tube length, m (tail at 0, nose shoulder at L_BODY)
AP_L_NOSE = 4  # nose cone length, m
AP_S_BASE = 5  # area the nose grows to = base area, m^2
AP_X_NOSE_CP = 6  # potential-flow CP of the nose cone, m from tail
AP_A_PLAN = 7  # planform area (body + nose), m^2
AP_X_PLAN = 8  # planform centroid, m from tail
AP_BASE_LIFT = 9  # leading-face lift factor of the flat base in tail-first flow (1 = slender-body theory)
AP_FRICTION_AREA = 10  # (1 + 1/(2 f_B)) A_wet / A_ref: skin-friction Cd per unit Cf
AP_REL_ROUGHNESS = 11  # roughness / total length
AP_CD_NOSE_PRESSURE = 12  # nose pressure drag coefficient, eq. 118 (corrected: 0.8 sin^2 phi)
AP_TRAIL_BOATTAIL = 13  # base-drag factor of the nose as the trailing end (OpenRocket boattail rule)
AP_N_STATIONS = 14  # number of crossflow strips n; then z_i (n values, m from tail), K d_i w_i (n values, m^2)
AP_HEADER = 15

BODY_LIFT_K = 1.1  # OpenRocket BODY_LIFT_K (eq. 110)
N_STATIONS_BODY = 12  # Gauss-Legendre points on the body tube
N_STATIONS_NOSE = 10  # Gauss-Legendre points on the nose cone
_ALPHA_PEAK = 17.0 * math.pi / 180.0  # OpenRocket axial-drag multiplier peak
_MUL_PEAK = 1.3
_RE_MIN = 1.0e4  # below this the turbulent Cf formula is frozen (OpenRocket: constant below 1e4)


def nose_profile(shape: str, length_m: float, radius_m: float, x_from_tip_m: np.ndarray) -> np.ndarray:
    """Radius of the nose cone at a distance from its tip.

    Parameters
    ----------
    shape : {"ogive", "conical", "ellipsoid"}
        ``ogive`` is the tangent ogive.
    length_m, radius_m : float
        Nose length and base radius, m.
    x_from_tip_m : np.ndarray
        Stations, m from the tip, in ``[0, length_m]``.

    Returns
    -------
    np.ndarray
        Local radius, m.
    """
    x = np.clip(np.asarray(x_from_tip_m, dtype=float), 0.0, length_m)
    if shape == "conical":
        return radius_m * x / length_m
    if shape == "ellipsoid":
        s = 1.0 - x / length_m
        return radius_m * np.sqrt(np.maximum(0.0, 1.0 - s * s))
    if shape == "ogive":
        rho_o = (radius_m * radius_m + length_m * length_m) / (2.0 * radius_m)
        return np.sqrt(np.maximum(0.0, rho_o * rho_o - (length_m - x) ** 2)) + radius_m - rho_o
    raise ValueError(f"unknown nose shape {shape!r}")


def aero_params(airframe: AirframeConfig, base_lift_factor: float | None = None) -> np.ndarray:
    """Build the float64 parameter array of :func:`aero_forces_moments`.

    Parameters
    ----------
    airframe : AirframeConfig
        Body diameter and length, nose length and shape, skin roughness (m).
    base_lift_factor : float, optional
        Default ``airframe.tail_first_base_lift_factor``. Fraction of the slender-body lift
        ``2 S sin(a) cos(a)`` developed by the flat base when it is the
        leading face (tail-first flow). 1 = slender-body momentum theory (default), 0 = none (fully
        separated leading edge). It decides the static stability of the tail-first descent
        (docs/aero.md, "Stability").

    Returns
    -------
    np.ndarray, shape (AP_HEADER + 2 n,)
    """
    if base_lift_factor is None:
        base_lift_factor = airframe.tail_first_base_lift_factor
    d = airframe.body_diameter_m
    r = 0.5 * d
    lb = airframe.body_length_m
    ln = airframe.nose_length_m
    lt = lb + ln
    a_ref = math.pi * r * r
    shape = airframe.nose_shape

    # nose geometry by dense quadrature (x from the tip)
    xg, wg = np.polynomial.legendre.leggauss(200)
    x = 0.5 * ln * (xg + 1.0)
    w = 0.5 * ln * wg
    rn = nose_profile(shape, ln, r, x)
    vol = float(np.sum(w * math.pi * rn * rn))
    x_cp_tip = (ln * a_ref - vol) / a_ref  # Barrowman: (l A(l) - V) / (A(l) - A(0))
    # wetted area of the nose: arc length of the profile (fine polyline, robust at the ellipsoid's tip)
    xs = np.linspace(0.0, ln, 20001)
    rs = nose_profile(shape, ln, r, xs)
    ds = np.hypot(np.diff(xs), np.diff(rs))
    wet_nose = float(np.sum(2.0 * math.pi * 0.5 * (rs[1:] + rs[:-1]) * ds))
    wet = math.pi * d * lb + wet_nose
    fineness = lt / d

    # crossflow strips: Gauss-Legendre on the body tube and on the nose (z from the tail)
    gb, wb = np.polynomial.legendre.leggauss(N_STATIONS_BODY)
    gn, wn = np.polynomial.legendre.leggauss(N_STATIONS_NOSE)
    zb = 0.5 * lb * (gb + 1.0)
    kwb = BODY_LIFT_K * d * 0.5 * lb * wb
    zn = lb + 0.5 * ln * (gn + 1.0)
    kwn = BODY_LIFT_K * 2.0 * nose_profile(shape, ln, r, lt - zn) * 0.5 * ln * wn
    z = np.concatenate([zb, zn])
    kw = np.concatenate([kwb, kwn])
    a_plan = float(np.sum(kw)) / BODY_LIFT_K
    x_plan = float(np.sum(kw * z)) / (BODY_LIFT_K * a_plan)

    sin_phi = r / math.sqrt(r * r + ln * ln)  # cone half-angle of eq. 118
    gamma = ln / d  # OpenRocket boattail rule: length / (d_fore - d_aft)
    trail = 1.0 if gamma < 1.0 else (0.0 if gamma > 3.0 else (3.0 - gamma) / 2.0)

    n = z.size
    p = np.zeros(AP_HEADER + 2 * n)
    p[AP_A_REF] = a_ref
    p[AP_D_REF] = d
    p[AP_L_TOTAL] = lt
    p[AP_L_BODY] = lb
    p[AP_L_NOSE] = ln
    p[AP_S_BASE] = a_ref
    p[AP_X_NOSE_CP] = lt - x_cp_tip
    p[AP_A_PLAN] = a_plan
    p[AP_X_PLAN] = x_plan
    p[AP_BASE_LIFT] = base_lift_factor
    p[AP_FRICTION_AREA] = (1.0 + 1.0 / (2.0 * fineness)) * wet / a_ref
    p[AP_REL_ROUGHNESS] = airframe.surface_roughness_m / lt
    p[AP_CD_NOSE_PRESSURE] = 0.8 * sin_phi * sin_phi
    p[AP_TRAIL_BOATTAIL] = trail
    p[AP_N_STATIONS] = n
    p[AP_HEADER : AP_HEADER + n] = z
    p[AP_HEADER + n : AP_HEADER + 2 * n] = kw
    return p


@njit(cache=True)
def axial_multiplier(alpha_fold_rad: float) -> float:
    """OpenRocket's axial-drag multiplier ``C_A / C_D0`` for ``alpha`` folded into ``[0, pi/2]``.

    Cubic from 1 (0 deg) to 1.3 (17 deg) with zero end slopes, then quartic to 0 at 90 deg with zero first
    and second derivative there.
    """
    a = min(max(alpha_fold_rad, 0.0), 0.5 * math.pi)
    if a < _ALPHA_PEAK:
        s = a / _ALPHA_PEAK
        return 1.0 + (_MUL_PEAK - 1.0) * s * s * (3.0 - 2.0 * s)
    sa = _ALPHA_PEAK - 0.5 * math.pi  # p(s) = c3 s^3 + c4 s^4, s = a - pi/2
    s = a - 0.5 * math.pi
    c4 = -3.0 * _MUL_PEAK / sa**4
    c3 = 4.0 * _MUL_PEAK / sa**3
    return s * s * s * (c3 + c4 * s)


@njit(cache=True)
def _base_drag(mach: float) -> float:
    """Base drag coefficient of a flat base, eq. 117 (reference: base area)."""
    if mach < 1.0:
        return 0.12 + 0.13 * mach * mach
    return 0.25 / mach


@njit(cache=True)
def _stagnation_drag(mach: float) -> float:
    """Drag coefficient of a flat leading face (OpenRocket stagnation-pressure rule, subsonic form)."""
    m = min(mach, 1.0)
    m2 = m * m
    return 0.85 * (1.0 + m2 / 4.0 + m2 * m2 / 40.0)


@njit(cache=True)
def skin_friction_cd(reynolds: float, mach: float, params: np.ndarray) -> float:
    """Skin-friction drag coefficient (reference area A_ref), eqs. 119-121.

    Parameters
    ----------
    reynolds : float
        Reynolds number on the total length, ``rho |v| L / mu``.
    mach : float
        Mach number.
    params : np.ndarray
        From :func:`aero_params`.
    """
    re = max(reynolds, _RE_MIN)
    cf = 1.0 / (1.5 * math.log(re) - 5.6) ** 2  # eq. 119 (turbulent)
    corr = 1.0 - 0.1 * mach * mach  # eq. 120 (subsonic compressibility)
    cf *= corr
    rough = params[AP_REL_ROUGHNESS]
    if rough > 0.0:
        cf = max(cf, 0.032 * rough**0.2 * corr)  # eq. 121: roughness-limited value
    return cf * params[AP_FRICTION_AREA]


@njit(cache=True)
def axial_force_coefficient(alpha_rad: float, mach: float, reynolds: float, params: np.ndarray) -> float:
    """Axial force coefficient ``C_A`` (positive = force toward the tail, -z body).

    Parameters
    ----------
    alpha_rad : float
        Angle of attack in ``[0, pi]`` (angle between +z body and the airspeed).
    mach, reynolds : float
        Mach number and Reynolds number on the total length.
    params : np.ndarray
        From :func:`aero_params`.
    """
    cf = skin_friction_cd(reynolds, mach, params)
    if alpha_rad <= 0.5 * math.pi:
        cd0 = cf + _base_drag(mach) + params[AP_CD_NOSE_PRESSURE]
        return axial_multiplier(alpha_rad) * cd0
    cd0 = cf + _stagnation_drag(mach) + params[AP_TRAIL_BOATTAIL] * _base_drag(mach)
    return -axial_multiplier(math.pi - alpha_rad) * cd0


@njit(cache=True)
def aero_forces_moments(
    v_air_b: np.ndarray,
    omega_b: np.ndarray,
    rho: float,
    a_sound: float,
    mu: float,
    cg_from_tail_m: float,
    params: np.ndarray,
):
    """Aerodynamic force and moment about the centre of mass, body axes (eqs. 25, 29, 110-125 generalised).

    Parameters
    ----------
    v_air_b : np.ndarray, shape (3,)
        Velocity of the vehicle relative to the air, body axes, m/s (``R_bn (v_n - wind_n)``).
    omega_b : np.ndarray, shape (3,)
        Angular velocity of the body relative to n, body axes, rad/s.
    rho : float
        Air density, kg/m^3.
    a_sound : float
        Speed of sound, m/s.
    mu : float
        Dynamic viscosity, Pa s.
    cg_from_tail_m : float
        Current centre of mass, m from the tail.
    params : np.ndarray
        From :func:`aero_params`.

    Returns
    -------
    F_b : np.ndarray, shape (3,)
        Aerodynamic force, body axes, N.
    M_b : np.ndarray, shape (3,)
        Aerodynamic moment about the centre of mass, body axes, N m.
    """
    vx = v_air_b[0]
    vy = v_air_b[1]
    vz = v_air_b[2]
    wx = omega_b[0]
    wy = omega_b[1]
    v2 = vx * vx + vy * vy + vz * vz
    v = math.sqrt(v2)
    fx = 0.0
    fy = 0.0
    mx = 0.0
    my = 0.0

    # axial force (no moment: it acts on the centre line)
    fz = 0.0
    if v > 0.0:
        alpha = math.atan2(math.sqrt(vx * vx + vy * vy), vz)
        mach = v / a_sound
        reynolds = rho * v * params[AP_L_TOTAL] / max(mu, 1e-12)
        fz = -0.5 * rho * v2 * params[AP_A_REF] * axial_force_coefficient(alpha, mach, reynolds, params)

    # potential-flow lift of the leading end, at its CP, with the local lateral airspeed
    if vz >= 0.0:
        r = params[AP_X_NOSE_CP] - cg_from_tail_m
        c = -rho * params[AP_S_BASE] * vz
    else:
        r = -cg_from_tail_m
        c = rho * params[AP_S_BASE] * params[AP_BASE_LIFT] * vz  # vz < 0: -rho S |vz|
    px = c * (vx + r * wy)
    py = c * (vy - r * wx)
    fx += px
    fy += py
    mx -= r * py
    my += r * px

    # crossflow (body lift + rotational damping), strip by strip
    n = int(params[AP_N_STATIONS])
    cg = cg_from_tail_m
    for i in range(n):
        ri = params[AP_HEADER + i] - cg
        ux = vx + ri * wy
        uy = vy - ri * wx
        k = -0.5 * rho * params[AP_HEADER + n + i] * math.sqrt(ux * ux + uy * uy)
        sx = k * ux
        sy = k * uy
        fx += sx
        fy += sy
        mx -= ri * sy
        my += ri * sx

    f_b = np.empty(3)
    m_b = np.empty(3)
    f_b[0] = fx
    f_b[1] = fy
    f_b[2] = fz
    m_b[0] = mx
    m_b[1] = my
    m_b[2] = 0.0  # eq. 122: no roll moment
    return f_b, m_b


# --- analysis helpers (Python; steady flow, omega = 0) --------------------------------------------------------


def _cn_parts(alpha_rad: float, params: np.ndarray):
    """(C_N potential, its CP from tail, C_N crossflow, its CP from tail)."""
    s, c = math.sin(alpha_rad), math.cos(alpha_rad)
    if c >= 0.0:
        cn_pot = 2.0 * params[AP_S_BASE] / params[AP_A_REF] * s * c
        x_pot = params[AP_X_NOSE_CP]
    else:
        cn_pot = -2.0 * params[AP_S_BASE] * params[AP_BASE_LIFT] / params[AP_A_REF] * s * c
        x_pot = 0.0
    cn_cf = BODY_LIFT_K * params[AP_A_PLAN] / params[AP_A_REF] * s * s
    return cn_pot, x_pot, cn_cf, params[AP_X_PLAN]


def normal_force_coefficient(alpha_rad: float, mach: float, params: np.ndarray) -> float:
    """Normal force coefficient ``C_N`` (reference area A_ref), positive opposing the lateral airspeed.

    ``mach`` is accepted for the interface; A.1 applies no compressibility correction to ``C_N`` (the
    vehicle stays below Mach 0.3).
    """
    cn_pot, _, cn_cf, _ = _cn_parts(alpha_rad, params)
    return cn_pot + cn_cf


def cp_from_tail_m(alpha_rad: float, mach: float, params: np.ndarray) -> float:
    """Centre of pressure of the normal force, m from the tail (the limit at 0 and pi)."""
    a = min(max(alpha_rad, 1e-9), math.pi - 1e-9)
    cn_pot, x_pot, cn_cf, x_cf = _cn_parts(a, params)
    return (cn_pot * x_pot + cn_cf * x_cf) / (cn_pot + cn_cf)


def pitching_moment_coefficient(alpha_rad: float, mach: float, cg_from_tail_m: float, params: np.ndarray) -> float:
    """Static pitching moment coefficient about the CG (reference A_ref d_ref).

    Sign: positive turns the vehicle toward larger ``alpha`` (away from nose-first flight). Statically
    stable where ``dC_m/dalpha < 0``.
    """
    cn_pot, x_pot, cn_cf, x_cf = _cn_parts(alpha_rad, params)
    return (cn_pot * (x_pot - cg_from_tail_m) + cn_cf * (x_cf - cg_from_tail_m)) / params[AP_D_REF]


def drag_coefficient(alpha_rad: float, speed_m_s: float, rho: float, a_sound: float, mu: float, params: np.ndarray):
    """Drag coefficient along the airspeed, ``C_D = C_A cos(alpha) + C_N sin(alpha)`` (reference A_ref)."""
    mach = speed_m_s / a_sound
    reynolds = rho * speed_m_s * params[AP_L_TOTAL] / mu
    ca = axial_force_coefficient(alpha_rad, mach, reynolds, params)
    return ca * math.cos(alpha_rad) + normal_force_coefficient(alpha_rad, mach, params) * math.sin(alpha_rad)
