"""6-DOF rigid-body dynamics of the VTVL rocket and the per-tick RK4 integrator (numba hot path).

Equations (paper §3, "First Model" §4.1, eqs. 31-36, generalised; docs/physics.md):

* ``p_dot = v``                                                         (36)
* ``v_dot = R_nb (F_aero + F_thrust) / m + [0, 0, -g]``                 (35)
* ``q_dot = 1/2 q_nb ⊗ [0, omega]``, normalised after every step        (32, 34)
* ``I omega_dot + J Omega_dot z = tau - omega x (I omega + J Omega z)``  (31, 33 with the wheel)
* ``J (omega_dot_z + Omega_dot) = -u_z``                                (wheel rotor; body receives +u_z)

``I = diag(I_t, I_t, I_a)`` is the whole vehicle's inertia about the current CG (wheel rotor included as
if locked), ``J`` the rotor inertia and ``Omega`` the wheel speed relative to the body. Eliminating
``Omega_dot`` gives ``(I - J z z^T) omega_dot = tau + u_z z - omega x H``. Torque-free, the angular
momentum ``R_nb H`` is conserved exactly by the continuous equations, wheel spinning or not.

Mass and inertia vary with time through the motors' delivered impulse (:mod:`.massprops`); the ``I_dot``
and jet-damping terms are neglected (as in the paper).

State layout (one place, named indices; ``SL_*`` slices for Python use):

====== ======= =====================================================
index  name    meaning
====== ======= =====================================================
0:3    P       position of the CG, m, n frame (ENU, pad origin)
3:6    V       velocity of the CG, m/s, n frame
6:10   Q       attitude q_nb, Hamilton scalar first
10:13  W       angular velocity of b w.r.t. n, rad/s, body axes
13     WS      reaction-wheel speed relative to the body, rad/s
====== ======= =====================================================
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vtvl_common.atmosphere import isa
from vtvl_common.quaternion import rotmat_elements
from vtvl_common.vehicle.aero import aero_forces_moments
from vtvl_common.vehicle.massprops import mass_properties
from vtvl_common.vehicle.motor import impulse_at, thrust_at

from .actuators import gimbal_angles, gimbal_force, wheel_torque

# --- state layout ---------------------------------------------------------------------------------------
IX_P = 0
IX_V = 3
IX_Q = 6
IX_W = 10
IX_WS = 13
NX = 14
SL_P = slice(IX_P, IX_P + 3)
SL_V = slice(IX_V, IX_V + 3)
SL_Q = slice(IX_Q, IX_Q + 4)
SL_W = slice(IX_W, IX_W + 3)

# --- general parameter array (float64) ------------------------------------------------------------------
P_G = 0  # gravity, m/s^2 (0 only in tests)
P_GIMBAL_LIMIT = 1  # rad
P_PIVOT = 2  # gimbal pivot (COT), m from tail
P_WHEEL_J = 3  # kg m^2
P_WHEEL_MAX_TORQUE = 4  # N m
P_WHEEL_MAX_SPEED = 5  # rad/s
P_PAD_ALT = 6  # m
P_P0 = 7  # Pa
P_T0 = 8  # K
P_AERO_ON = 9  # 1.0 / 0.0
P_T_IGN_A = 10  # ascent ignition time, s (inf: not ignited)
P_T_IGN_L = 11  # landing ignition time, s (inf: not commanded)
P_BODY_RADIUS = 12  # outer radius of the body tube, m
P_N_RIMS = 13  # number of contact rims in use (float), <= N_RIMS_MAX
P_RIM_Z = 14  # P_RIM_Z + i: axial position of contact rim i, m from the tail (0: tail, last: nose tip)
N_NOSE_STATIONS = 16  # nose profile stations, shoulder to tip
N_RIMS_MAX = 1 + N_NOSE_STATIONS  # the tail rim + the nose stations
P_RIM_R = P_RIM_Z + N_RIMS_MAX  # P_RIM_R + i: radius of contact rim i, m (0 at the nose tip)
P_MIS_X = P_RIM_R + N_RIMS_MAX  # thrust-axis misalignment about body x, rad
P_MIS_Y = P_MIS_X + 1  # thrust-axis misalignment about body y, rad
P_SIZE = P_MIS_Y + 1

# --- diagnostics array, evaluated at each output instant -----------------------------------------------
DG_A_N = 0  # 0:3 acceleration of the CG, m/s^2, n
DG_SF_B = 3  # 3:6 specific force, m/s^2, body: (aero + thrust + ground normal)/m
DG_MASS = 6  # kg
DG_CG = 7  # m from tail
DG_IT = 8  # kg m^2
DG_IA = 9  # kg m^2
DG_THRUST_A = 10  # N
DG_THRUST_L = 11  # N
DG_GIMBAL_X = 12  # rad, deflection about body x
DG_GIMBAL_Y = 13  # rad, deflection about body y
DG_WHEEL_TORQUE = 14  # N m on the body
DG_IMPULSE_A = 15  # N s delivered
DG_IMPULSE_L = 16  # N s delivered
DG_TAIL_Z = 17  # m, height of the tail point
ND = 18

# --- command columns of the per-segment input -----------------------------------------------------------
U_X = 0
U_Y = 1
U_Z = 2
U_DX = 3  # disturbance moment on the airborne body, N m, body axes (DisturbanceConfig)
U_DY = 4
U_DZ = 5
NU = 6

# --- event outputs of integrate_tick -------------------------------------------------------------------
EV_LIFTOFF_T = 0
EV_APOGEE_T = 1
EV_APOGEE_Z = 2
EV_TOUCHDOWN_T = 3
EV_N_DONE = 4  # number of breakpoints reached (rows of X_out filled)
EV_SIZE = 5

# flags (int64 array, in/out)
FL_ON_PAD = 0
FL_APOGEE_ARMED = 1
FL_TOUCHDOWN_ARMED = 2  # 0 from liftoff until the contact point has cleared TOUCHDOWN_ARM_HEIGHT_M
FL_SIZE = 3

#: root-finding tolerance on event instants, s
EVENT_TOL_S = 1e-8

#: after liftoff, touchdown is armed once the lowest point of the airframe is this high, m; a hop that never
#: clears it ends (touchdown) when the lowest point sinks this far below the pad instead.
TOUCHDOWN_ARM_HEIGHT_M = 1e-3


def set_contact_geometry(P: np.ndarray, airframe) -> None:
    """Write the airframe's contact geometry into the general parameter array ``P`` (in place).

    The airframe is a convex solid of revolution: the body tube ``[0, L_b]`` (m from the tail) of radius
    ``R`` and the nose cone ``[L_b, L_b + L_n]`` (profile :func:`.aero.nose_profile`; ogive, cone and
    ellipsoid are all concave in radius, so the solid is convex). Its lowest point therefore lies on one
    of its circular cross-sections ("rims"): the tail rim ``(0, R)``, or a nose station ``(z_i, r_i)``
    from the shoulder ``(L_b, R)`` to the tip ``(L_b + L_n, 0)``. The nose stations are spaced
    quadratically toward the tip, where the profile curves most.

    Parameters
    ----------
    P : np.ndarray (P_SIZE,)
        General parameter array (``P_BODY_RADIUS``, ``P_N_RIMS``, ``P_RIM_Z``, ``P_RIM_R`` are written).
    airframe : AirframeConfig
        ``body_diameter_m``, ``body_length_m``, ``nose_length_m``, ``nose_shape``.
    """
    from vtvl_common.vehicle.aero import nose_profile

    r = 0.5 * airframe.body_diameter_m
    lb = airframe.body_length_m
    ln = airframe.nose_length_m
    # distance from the tip: ln at the shoulder down to 0 at the tip, denser near the tip
    k = np.arange(N_NOSE_STATIONS, dtype=np.float64) / (N_NOSE_STATIONS - 1)
    x_tip = ln * (1.0 - k) ** 2
    P[P_BODY_RADIUS] = r
    P[P_N_RIMS] = float(N_RIMS_MAX)
    P[P_RIM_Z] = 0.0
    P[P_RIM_R] = r
    P[P_RIM_Z + 1 : P_RIM_Z + N_RIMS_MAX] = lb + ln - x_tip
    P[P_RIM_R + 1 : P_RIM_R + N_RIMS_MAX] = nose_profile(airframe.nose_shape, ln, r, x_tip)
    P[P_RIM_R + 1] = r  # the shoulder exactly
    P[P_RIM_R + N_RIMS_MAX - 1] = 0.0  # the tip exactly


@njit(cache=True)
def evaluate(t, x, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag):
    """State derivative and diagnostics at one instant (fills ``xdot`` (NX,) and ``diag`` (ND,)).

    Parameters
    ----------
    t : float
        Sim time, s.
    x : np.ndarray (NX,)
        State (layout above).
    u : np.ndarray (3,)
        Delayed moment command ``[u_x, u_y]`` of the gimbal and ``u_z`` of the wheel, N m, body.
    wind_n : np.ndarray (3,)
        Velocity of the air, m/s, n (held over the tick).
    on_pad : bool
        Vehicle resting on the pad: rigid-body state frozen (ground normal force), only the wheel moves.
    P, MP : np.ndarray
        General (``P_*``) and mass-property (:mod:`.massprops`) parameters.
    at, af, ac, lt, lf, lc : np.ndarray
        Ascent / landing thrust curves: time s, thrust N, cumulative impulse N s.
    aero_p : np.ndarray
        :func:`.aero.aero_params` array.
    xdot, diag : np.ndarray
        Outputs.
    """
    g = P[P_G]
    ta = t - P[P_T_IGN_A]
    tl = t - P[P_T_IGN_L]
    thr_a = thrust_at(ta, at, af)
    thr_l = thrust_at(tl, lt, lf)
    imp_a = impulse_at(ta, at, af, ac)
    imp_l = impulse_at(tl, lt, lf, lc)
    m, cg, it, ia = mass_properties(imp_a, imp_l, MP)
    thr = thr_a + thr_l
    fx, fy, fz, mx, my, mz = gimbal_force(u[U_X], u[U_Y], thr, cg - P[P_PIVOT], P[P_GIMBAL_LIMIT])
    if P[P_MIS_X] != 0.0 or P[P_MIS_Y] != 0.0:
        # a fixed mounting error of the thrust axis: rotate the thrust vector about body x, then y, and take
        # its moment with the same signed lever r_cot = (0, 0, -l)
        cx, sx = math.cos(P[P_MIS_X]), math.sin(P[P_MIS_X])
        cy, sy = math.cos(P[P_MIS_Y]), math.sin(P[P_MIS_Y])
        fy1 = cx * fy - sx * fz
        fz1 = sx * fy + cx * fz
        fx2 = cy * fx + sy * fz1
        fz2 = -sy * fx + cy * fz1
        fx, fy, fz = fx2, fy1, fz2
        lev = cg - P[P_PIVOT]
        mx, my = lev * fy, -lev * fx
    ws = x[IX_WS]
    jw = P[P_WHEEL_J]
    uz = wheel_torque(u[U_Z], ws, P[P_WHEEL_MAX_TORQUE], P[P_WHEEL_MAX_SPEED])

    qw, qx, qy, qz = x[IX_Q], x[IX_Q + 1], x[IX_Q + 2], x[IX_Q + 3]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotmat_elements(qw, qx, qy, qz)
    wx, wy, wz = x[IX_W], x[IX_W + 1], x[IX_W + 2]

    # body-axis force and moment about the CG (thrust + aero) and the wheel torque
    fbx, fby, fbz = fx, fy, fz
    tbx, tby, tbz = mx, my, mz + uz
    if not on_pad:
        tbx += u[U_DX]
        tby += u[U_DY]
        tbz += u[U_DZ]
    if P[P_AERO_ON] != 0.0:
        vax = x[IX_V] - wind_n[0]
        vay = x[IX_V + 1] - wind_n[1]
        vaz = x[IX_V + 2] - wind_n[2]
        if on_pad:
            vax = -wind_n[0]
            vay = -wind_n[1]
            vaz = -wind_n[2]
        v_air_b = np.empty(3)
        v_air_b[0] = r00 * vax + r10 * vay + r20 * vaz
        v_air_b[1] = r01 * vax + r11 * vay + r21 * vaz
        v_air_b[2] = r02 * vax + r12 * vay + r22 * vaz
        _tk, _p, rho, a_snd, mu = isa(P[P_PAD_ALT] + x[IX_P + 2], P[P_P0], P[P_T0])
        fa, ma = aero_forces_moments(v_air_b, x[IX_W : IX_W + 3], rho, a_snd, mu, cg, aero_p)
        fbx += fa[0]
        fby += fa[1]
        fbz += fa[2]
        tbx += ma[0]
        tby += ma[1]
        tbz += ma[2]

    inv_m = 1.0 / m
    anx = (r00 * fbx + r01 * fby + r02 * fbz) * inv_m
    any_ = (r10 * fbx + r11 * fby + r12 * fbz) * inv_m
    anz = (r20 * fbx + r21 * fby + r22 * fbz) * inv_m - g

    if on_pad:
        for i in range(NX):
            xdot[i] = 0.0
        xdot[IX_WS] = -uz / jw  # the pad reacts the wheel torque
        anx = 0.0
        any_ = 0.0
        anz = 0.0
        sfx = r20 * g
        sfy = r21 * g
        sfz = r22 * g
    else:
        xdot[IX_P] = x[IX_V]
        xdot[IX_P + 1] = x[IX_V + 1]
        xdot[IX_P + 2] = x[IX_V + 2]
        xdot[IX_V] = anx
        xdot[IX_V + 1] = any_
        xdot[IX_V + 2] = anz
        # q_dot = 1/2 q ⊗ (0, w)
        xdot[IX_Q] = 0.5 * (-qx * wx - qy * wy - qz * wz)
        xdot[IX_Q + 1] = 0.5 * (qw * wx + qy * wz - qz * wy)
        xdot[IX_Q + 2] = 0.5 * (qw * wy - qx * wz + qz * wx)
        xdot[IX_Q + 3] = 0.5 * (qw * wz + qx * wy - qy * wx)
        hx = it * wx
        hy = it * wy
        hz = ia * wz + jw * ws
        rx = tbx - (wy * hz - wz * hy)
        ry = tby - (wz * hx - wx * hz)
        rz = tbz - (wx * hy - wy * hx)
        wdz = rz / (ia - jw)
        xdot[IX_W] = rx / it
        xdot[IX_W + 1] = ry / it
        xdot[IX_W + 2] = wdz
        xdot[IX_WS] = -uz / jw - wdz
        sfx = fbx * inv_m
        sfy = fby * inv_m
        sfz = fbz * inv_m

    thx, thy = gimbal_angles(fx, fy, fz)
    diag[DG_A_N] = anx
    diag[DG_A_N + 1] = any_
    diag[DG_A_N + 2] = anz
    diag[DG_SF_B] = sfx
    diag[DG_SF_B + 1] = sfy
    diag[DG_SF_B + 2] = sfz
    diag[DG_MASS] = m
    diag[DG_CG] = cg
    diag[DG_IT] = it
    diag[DG_IA] = ia
    diag[DG_THRUST_A] = thr_a
    diag[DG_THRUST_L] = thr_l
    diag[DG_GIMBAL_X] = thx
    diag[DG_GIMBAL_Y] = thy
    diag[DG_WHEEL_TORQUE] = uz
    diag[DG_IMPULSE_A] = imp_a
    diag[DG_IMPULSE_L] = imp_l
    diag[DG_TAIL_Z] = x[IX_P + 2] - cg * r22


@njit(cache=True)
def cg_from_tail(t, P, MP, at, af, ac, lt, lf, lc):
    """Centre of mass at time ``t`` (s), m from the tail."""
    imp_a = impulse_at(t - P[P_T_IGN_A], at, af, ac)
    imp_l = impulse_at(t - P[P_T_IGN_L], lt, lf, lc)
    return mass_properties(imp_a, imp_l, MP)[1]


@njit(cache=True)
def contact_point(t, x, P, MP, at, af, ac, lt, lf, lc):
    """Lowest point of the airframe: its height and vertical velocity, and where on the airframe it is.

    The lowest point of rim ``i`` (axial position ``z_i`` from the tail, radius ``r_i``) is
    ``p_z + (z_i - cg) a_z - r_i sin(tilt)``, ``a_z = (R_nb)_zz`` the vertical component of body z and
    ``sin(tilt) = sqrt((R_nb)_zx^2 + (R_nb)_zy^2)``; the minimum over the rims (:func:`set_contact_geometry`)
    is the contact height. Its body position is ``r_c = (z_i - cg) z + r_i d``, ``d`` the unit body-xy
    direction pointing most downward, and its velocity ``v_z + (R_nb (omega x r_c))_z`` (the slow drift of
    the CG through the structure as propellant burns is not included).

    Parameters
    ----------
    t : float
        Sim time, s (for the current CG).
    x : np.ndarray (NX,)
        State.
    P, MP, at, af, ac, lt, lf, lc
        See :func:`evaluate`.

    Returns
    -------
    height_m : float
        Height of the lowest point above the pad (n z), m.
    vertical_speed_m_s : float
        n-z velocity of that material point, m/s.
    from_tail_m : float
        Axial position of the touching rim, m from the tail (0: tail rim; ``L_b + L_n``: nose tip).
    """
    cg = cg_from_tail(t, P, MP, at, af, ac, lt, lf, lc)
    qw, qx, qy, qz = x[IX_Q], x[IX_Q + 1], x[IX_Q + 2], x[IX_Q + 3]
    # bottom row of R_nb: n-z components of the body axes
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    st = math.sqrt(r20 * r20 + r21 * r21)
    pz = x[IX_P + 2]
    best = math.inf
    ib = 0
    for i in range(int(P[P_N_RIMS])):
        h = pz + (P[P_RIM_Z + i] - cg) * r22 - P[P_RIM_R + i] * st
        if h < best:
            best = h
            ib = i
    zc = P[P_RIM_Z + ib] - cg
    rc = P[P_RIM_R + ib]
    cx = 0.0
    cy = 0.0
    if st > 0.0:
        cx = -rc * r20 / st
        cy = -rc * r21 / st
    wx, wy, wz = x[IX_W], x[IX_W + 1], x[IX_W + 2]
    ox = wy * zc - wz * cy
    oy = wz * cx - wx * zc
    oz = wx * cy - wy * cx
    vz = x[IX_V + 2] + r20 * ox + r21 * oy + r22 * oz
    return best, vz, P[P_RIM_Z + ib]


@njit(cache=True)
def contact_height(t, x, P, MP, at, af, ac, lt, lf, lc):
    """Height (m, n z) of the lowest point of the airframe (:func:`contact_point`)."""
    return contact_point(t, x, P, MP, at, af, ac, lt, lf, lc)[0]


@njit(cache=True)
def rk4_step(t, x, h, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, out, work):
    """One classical RK4 step of length ``h`` (s) from ``(t, x)`` into ``out``; quaternion renormalised.

    ``work`` is a (5, NX) scratch array; on the pad only the wheel speed is integrated (and ``p_z`` follows
    the moving CG so the tail stays on the ground).
    """
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    xt = work[4]
    diag = np.empty(ND)
    evaluate(t, x, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, k1, diag)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k1[i]
    evaluate(t + 0.5 * h, xt, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, k2, diag)
    for i in range(NX):
        xt[i] = x[i] + 0.5 * h * k2[i]
    evaluate(t + 0.5 * h, xt, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, k3, diag)
    for i in range(NX):
        xt[i] = x[i] + h * k3[i]
    evaluate(t + h, xt, u, wind_n, on_pad, P, MP, at, af, ac, lt, lf, lc, aero_p, k4, diag)
    c = h / 6.0
    for i in range(NX):
        out[i] = x[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    n = math.sqrt(out[IX_Q] ** 2 + out[IX_Q + 1] ** 2 + out[IX_Q + 2] ** 2 + out[IX_Q + 3] ** 2)
    for i in range(IX_Q, IX_Q + 4):
        out[i] /= n
    if on_pad:
        out[IX_P + 2] = cg_from_tail(t + h, P, MP, at, af, ac, lt, lf, lc)


@njit(cache=True)
def _liftoff_margin(t, x, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag):
    """Upward acceleration (m/s^2) the vehicle resting at ``x`` would have at ``t`` if released."""
    evaluate(t, x, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag)
    return diag[DG_A_N + 2]


@njit(cache=True)
def _event_fn(kind, t, x, P, MP, at, af, ac, lt, lf, lc):
    """0: contact height; 1: v_z; 2: contact height + TOUCHDOWN_ARM_HEIGHT_M (touchdown not armed yet)."""
    if kind == 0:
        return contact_height(t, x, P, MP, at, af, ac, lt, lf, lc)
    if kind == 2:
        return contact_height(t, x, P, MP, at, af, ac, lt, lf, lc) + TOUCHDOWN_ARM_HEIGHT_M
    return x[IX_V + 2]


@njit(cache=True)
def _locate(kind, t, x, h, g0, g1, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, out, work):
    """Root of an event function on an RK4 step by re-integrating from the step start (Illinois method).

    ``g(s) = event(rk4(x, s))`` for ``s`` in ``[0, h]`` with ``g(0) = g0 > 0 >= g(h) = g1``. Returns
    ``s*`` (s) to ``EVENT_TOL_S`` and leaves the state at ``t + s*`` in ``out``.
    """
    a, b = 0.0, h
    ga, gb = g0, g1
    side = 0
    s = h
    for _ in range(200):
        if b - a <= EVENT_TOL_S:
            break
        s = (a * gb - b * ga) / (gb - ga) if gb != ga else 0.5 * (a + b)
        if not (a < s < b):
            s = 0.5 * (a + b)
        rk4_step(t, x, s, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, out, work)
        gs = _event_fn(kind, t + s, out, P, MP, at, af, ac, lt, lf, lc)
        if gs > 0.0:
            a, ga = s, gs
            if side == 1:
                gb *= 0.5
            side = 1
        else:
            b, gb = s, gs
            if side == -1:
                ga *= 0.5
            side = -1
        if gs == 0.0:
            a = b = s
            break
    s = b  # the first instant at or past the crossing
    rk4_step(t, x, s, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, out, work)
    return s


@njit(cache=True)
def _touchdown(t_td, x_td, iseg, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, X_out, D_out, ev):
    """Record the touchdown at ``t_td`` (state ``x_td``) as the last output row; returns status 1."""
    xdot = np.empty(NX)
    diag = np.empty(ND)
    ev[EV_TOUCHDOWN_T] = t_td
    X_out[iseg] = x_td
    evaluate(t_td, x_td, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag)
    D_out[iseg] = diag
    ev[EV_N_DONE] = iseg + 1
    return 1


@njit(cache=True)
def integrate_tick(x0, t_bp, seg_u, wind_n, flags, P, MP, at, af, ac, lt, lf, lc, aero_p, dt_max, X_out, D_out, ev):
    """Integrate over one tick through its breakpoints, locating liftoff, apogee and touchdown.

    Parameters
    ----------
    x0 : np.ndarray (NX,)
        State at ``t_bp[0]``.
    t_bp : np.ndarray (nb + 1,)
        ``t_bp[0]`` = tick start, then increasing breakpoints (sample instants, actuator switches, motor
        ignition/burnout), the last = tick end, s.
    seg_u : np.ndarray (nb, NU)
        Delayed command ``[u_x, u_y, u_z]`` (N m) applied on segment ``[t_bp[i], t_bp[i+1]]``.
    wind_n : np.ndarray (3,)
        Air velocity over the tick, m/s, n.
    flags : np.ndarray int64 (FL_SIZE,)
        ``FL_ON_PAD``, ``FL_APOGEE_ARMED``, ``FL_TOUCHDOWN_ARMED`` (in/out).
    P, MP, at, af, ac, lt, lf, lc, aero_p
        See :func:`evaluate`.
    dt_max : float
        Largest RK4 step, s; each segment is split into equal steps no longer than this.
    X_out : np.ndarray (nb, NX)
        State at each ``t_bp[i+1]`` (out); after touchdown the row of the touchdown segment holds the
        state at the touchdown instant.
    D_out : np.ndarray (nb, ND)
        Diagnostics (:data:`DG_*`) at the same instants, with the segment's command (out).
    ev : np.ndarray (EV_SIZE,)
        Event instants (NaN if none this tick) and the number of rows filled (out).

    Returns
    -------
    int
        0 normal, 1 touchdown (integration stopped at the touchdown instant).
    """
    nb = t_bp.shape[0] - 1
    for i in range(EV_SIZE):
        ev[i] = np.nan
    work = np.empty((5, NX))
    xa = x0.copy()
    xb = np.empty(NX)
    xdot = np.empty(NX)
    diag = np.empty(ND)
    status = 0
    have_a = False  # za, vza hold the contact height / velocity of xa
    za = 0.0
    vza = 0.0
    for iseg in range(nb):
        t_seg0 = t_bp[iseg]
        t_seg1 = t_bp[iseg + 1]
        u = seg_u[iseg]
        length = t_seg1 - t_seg0
        nsteps = max(1, math.ceil(length / dt_max - 1e-9))
        h = length / nsteps
        for j in range(nsteps):
            ta = t_seg0 + j * h
            tb = t_seg1 if j == nsteps - 1 else ta + h
            hh = tb - ta
            if flags[FL_ON_PAD] != 0:
                rk4_step(ta, xa, hh, u, wind_n, True, P, MP, at, af, ac, lt, lf, lc, aero_p, xb, work)
                if _liftoff_margin(tb, xb, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag) > 0.0:
                    # bisection on time (state frozen): first instant with upward net force
                    lo, hi = ta, tb
                    xa[IX_P + 2] = cg_from_tail(ta, P, MP, at, af, ac, lt, lf, lc)
                    if _liftoff_margin(ta, xa, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag) > 0.0:
                        hi = ta
                    while hi - lo > EVENT_TOL_S:
                        mid = 0.5 * (lo + hi)
                        xa[IX_P + 2] = cg_from_tail(mid, P, MP, at, af, ac, lt, lf, lc)
                        if _liftoff_margin(mid, xa, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag) > 0.0:
                            hi = mid
                        else:
                            lo = mid
                    t_lift = hi
                    # advance the wheel on the pad to t_lift, then fly the rest of the step
                    xl = np.empty(NX)
                    if t_lift > ta:
                        rk4_step(ta, xa, t_lift - ta, u, wind_n, True, P, MP, at, af, ac, lt, lf, lc, aero_p, xl, work)
                    else:
                        xl[:] = xa
                    xl[IX_P + 2] = cg_from_tail(t_lift, P, MP, at, af, ac, lt, lf, lc)
                    flags[FL_ON_PAD] = 0
                    flags[FL_APOGEE_ARMED] = 1
                    flags[FL_TOUCHDOWN_ARMED] = 0
                    ev[EV_LIFTOFF_T] = t_lift
                    if tb - t_lift > 0.0:
                        rk4_step(
                            t_lift, xl, tb - t_lift, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, xb, work
                        )
                    else:
                        xb[:] = xl
                have_a = False
            else:
                if not have_a:
                    za, vza, _zc = contact_point(ta, xa, P, MP, at, af, ac, lt, lf, lc)
                armed = flags[FL_TOUCHDOWN_ARMED] != 0
                if armed and za <= 0.0 and vza < 0.0:
                    # at or below the ground already and the lowest point moving down: touchdown now
                    return _touchdown(ta, xa, iseg, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, X_out, D_out, ev)
                rk4_step(ta, xa, hh, u, wind_n, False, P, MP, at, af, ac, lt, lf, lc, aero_p, xb, work)
                zb, vzb, _zc = contact_point(tb, xb, P, MP, at, af, ac, lt, lf, lc)
                # touchdown: a true sign change of the contact height on the step (of height + arm margin
                # while not armed, i.e. a hop that never cleared the margin)
                off = 0.0 if armed else TOUCHDOWN_ARM_HEIGHT_M
                if za + off > 0.0 and zb + off <= 0.0:
                    kind = 0 if armed else 2
                    s = _locate(
                        kind, ta, xa, hh, za + off, zb + off, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, xb, work
                    )
                    return _touchdown(
                        ta + s, xb, iseg, u, wind_n, P, MP, at, af, ac, lt, lf, lc, aero_p, X_out, D_out, ev
                    )
                if not armed and zb > TOUCHDOWN_ARM_HEIGHT_M:
                    flags[FL_TOUCHDOWN_ARMED] = 1
                if flags[FL_APOGEE_ARMED] != 0 and xa[IX_V + 2] > 0.0 and xb[IX_V + 2] <= 0.0:
                    xap = np.empty(NX)
                    s = _locate(
                        1,
                        ta,
                        xa,
                        hh,
                        xa[IX_V + 2],
                        xb[IX_V + 2],
                        u,
                        wind_n,
                        P,
                        MP,
                        at,
                        af,
                        ac,
                        lt,
                        lf,
                        lc,
                        aero_p,
                        xap,
                        work,
                    )
                    ev[EV_APOGEE_T] = ta + s
                    ev[EV_APOGEE_Z] = xap[IX_P + 2]
                    flags[FL_APOGEE_ARMED] = 0
                za = zb
                vza = vzb
                have_a = True
            xa[:] = xb
        X_out[iseg] = xa
        evaluate(t_seg1, xa, u, wind_n, flags[FL_ON_PAD] != 0, P, MP, at, af, ac, lt, lf, lc, aero_p, xdot, diag)
        D_out[iseg] = diag
    ev[EV_N_DONE] = nb
    return status
