"""Landing trajectory optimisation (paper §5.2), convexified, and the fire instant it chooses.

The paper's problem (eqs. 51-58): the thrust direction ``u(t)`` (tilt θ, azimuth φ) over the landing burn, with a
rate limit (eq. 56), the point-mass dynamics ``x'' = u T(t)/m(t) + g`` (eq. 57), upright at the end (eq. 55) and
the smallest touchdown speed (eq. 58). A solid motor's thrust magnitude ``T(t)`` is fixed; only its direction is
free. Solved as written it is non-convex (the paper: "too slow for real time; through convexification ... real
time use could be possible").

**Convexification.** Let ``a_k`` be the *mean* thrust acceleration over node interval ``k`` (ZOH). The relaxed set
``|a_k| <= A_k = T_k/m_k``, ``a_k,z >= A_k cos θ_max`` is convex, and it is exactly the set of means a solid
motor can fly: a thrust of fixed magnitude at the constant tilt ``θ = acos(a_z/A)`` whose azimuth sweeps a
distribution of mean resultant length ``ρ = |a_xy| / (A sin θ)`` (``ρ = 1``: a plain tilt, ``ρ = 0``: coning, the
azimuth turning uniformly) has mean ``a``. So a solution with ``|a_k| < A_k`` is not a throttle the motor lacks:
it is realised by coning (:class:`ConingRealiser`), and each solve reports how far from tight it is. Coning sheds
vertical Δv (``A (1 - cos θ)``) without building horizontal speed, which is how a vehicle with a Δv surplus
lands at burnout.

The problem per replan (cvxpy, parameters only change between solves, so it is compiled once (DPP) and solved
by Clarabel):

* nodes ``t_0 = max(now, ignition) ... t_N = burnout``, ``N`` intervals, half of them over the last
  ``end_window_s`` (the vehicle stops a few cm above the ground there: a dip between coarse nodes would be a
  contact before burnout); states ``p_k, v_k`` (CG, n frame);
* ``v_{k+1} = v_k + dt (a_k + w_k)``, ``p_{k+1} = p_k + dt v_k + dt²/2 (a_k + w_k)``, ``w_k = g + f_aero,k/m_k``
  with the **tilt-dependent aerodynamic force affine in the thrust direction**: for a tail-first descent at
  speed ``V`` the plant's aerodynamics give ``f_aero = f_0 + κ (1 - cos θ) e_z - λ sin θ e_tilt`` to good accuracy
  over 0-30° (``κ``, ``λ`` ∝ V², finite differences of :func:`vtvl_common.vehicle.aero.aero_forces_moments`), and
  ``1 - cos θ = 1 - a_z/A``, ``sin θ e_tilt = a_xy/A`` for the realised mean: so the aero term is affine in
  ``a_k`` and the problem stays convex. At 25 m/s ``κ ≈ 30 N`` exceeds the thrust (~15 N): tilting *brakes* more
  than it sheds, and the optimiser knows to shed only once the vehicle is slow (the issue's measured fact). The
  speeds come from the previous plan (one pass of successive convexification per replan);
* ``|a_k| <= A_k`` (``A_k`` from the exact impulse of the interval times the estimated thrust scale, over the
  mass), ``a_k,z >= A_k cos θ_max``; over the last ``upright_s`` of the burn ``a_k = A_k e_z`` (eq. 55);
* the mean direction turns at most ``ω_max dt`` per interval (eq. 56) (the first interval starts wherever the
  attitude loop has the vehicle: a hard bound from the current axis would make a tumbling start infeasible);
* the CG stays above the feet-on-the-ground height (soft, heavy penalty: the vehicle must not land before burnout),
  by ``R_feet sin θ_max`` more while the thrust may be tilted (a tilted vehicle meets the ground with one foot),
  and ends ``h_aim`` above it at burnout;
* minimise ``|v_N|² + 2 g (z_N - z_ground)`` (the squared touchdown speed of the fall after burnout, eq. 58)
  ``+ w_pos |p_N,xy - pad|²`` (the pad as the target) ``+ w_smooth Σ |a_{k+1} - a_k|²``
  ``+ w_shed Σ dt (A_k - a_k,z)²`` (the vertical thrust given up to tilt or coning, spread over the burn rather
  than concentrated in a hard cone the attitude loop cannot follow).

**Fire instant.** Before ignition the same problem is solved from the predicted ignition state for fire instants
now and a few ticks ahead (the coast to ignition propagated with drag), for a weak, nominal and strong motor
(the impulse is not known before it burns); the motor fires when "fire now" (refined to an instant inside the
coming tick) is at least as good as every later candidate in the worst case over the three motors.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .model import G, GuidanceModel, TurnAuthority, turn_authority_at

__all__ = [
    "AxisFollower",
    "coast_tumble",
    "TrajectoryConfig",
    "BurnPlan",
    "LandingOptimizer",
    "ConingRealiser",
    "coast",
    "LandingWindow",
    "landing_window",
]

_UP3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class TrajectoryConfig:
    """Parameters of the landing trajectory optimisation (the guidance config's ``trajectory.*``)."""

    nodes: int = 20
    max_tilt_rad: float = math.radians(35.0)
    max_turn_rate_rad_s: float = 2.0
    max_tilt_rate_rad_s: float = 0.5
    upright_s: float = 0.6
    upright_tilt_rad: float = math.radians(0.5)
    aim_height_m: float = 0.05
    pad_weight_1_s2: float = 0.02
    speed_limit_m_s: float = 1.4
    speed_limit_weight: float = 10.0
    smooth_weight_s2: float = 0.01
    ground_penalty_m_s2: float = 2000.0
    shed_weight_s3: float = 1.0
    end_window_s: float = 0.8
    floor_margin_m: float = 0.04
    cone_rate_rad_s: float = 3.0
    lead_s: float = 0.1
    lag_s: float = 0.0
    taper_s: float = 0.0


def _assign(param, value) -> None:
    """Set a cvxpy parameter's value without cvxpy's per-assignment check of its attributes (a projection and an
    ``allclose`` per parameter, ~1 ms of every replan across the ~20 parameters). The values are built here to the
    parameters' shapes and signs (the nonnegative ones are lengths, rates and thrust bounds); the shape is checked
    here, and :meth:`LandingOptimizer.solve` refuses a non-finite value as a failed solve."""
    val = np.asarray(value, dtype=float)
    if val.shape != param.shape:
        raise ValueError(f"landing program: parameter {param.name()} has shape {param.shape}, got {val.shape}")
    param.save_value(val)


@dataclass
class BurnPlan:
    """One solve: node times, states, mean thrust accelerations and their bounds, cost, how it went."""

    t_s: np.ndarray  # (N+1,)
    p_n: np.ndarray  # (N+1, 3)
    v_n: np.ndarray  # (N+1, 3)
    a_n: np.ndarray  # (N, 3) mean thrust acceleration per interval
    a_max: np.ndarray  # (N,) its magnitude bound A_k
    cost: float
    touchdown_speed_m_s: float
    status: str
    solve_s: float
    ground_violation_m: float = 0.0
    tightness: np.ndarray = field(default_factory=lambda: np.zeros(0))  # |a_k| / A_k
    c_n: np.ndarray | None = None  # (N, 3) the commanded means (a_n lags them with the loop's lag; None: a_n)

    @property
    def ok(self) -> bool:
        return self.status in ("optimal", "optimal_inaccurate")

    @property
    def commands(self) -> np.ndarray:
        """The mean thrust accelerations to command (N, 3): the realised ``a_n`` unless the plan models a lag."""
        return self.a_n if self.c_n is None else self.c_n

    def accel_at(self, t_s: float) -> tuple[np.ndarray, float]:
        """The commanded mean thrust acceleration and its bound over the interval containing ``t_s``."""
        k = int(np.clip(np.searchsorted(self.t_s, t_s, side="right") - 1, 0, len(self.a_n) - 1))
        return self.commands[k], float(self.a_max[k])

    def direction_at(self, t_s: float) -> np.ndarray:
        """The commanded thrust direction at ``t_s``, linear between the intervals' midpoints (a unit vector): the
        path a plain tilt turns along, whose rate the attitude loop is fed."""
        c = self.commands
        tm = 0.5 * (self.t_s[1:] + self.t_s[:-1])
        a = np.array([np.interp(t_s, tm, c[:, j]) for j in range(3)])
        return a / max(float(np.linalg.norm(a)), 1e-12)


def coast(
    model: GuidanceModel, p_n, v_n, axis_n, duration_s: float, landing_impulse_ns: float = 0.0, dt_s: float = 0.02
):
    """Propagate a point mass without thrust for ``duration_s`` (RK2, aerodynamics at a fixed body axis)."""
    p = np.array(p_n, dtype=float)
    v = np.array(v_n, dtype=float)
    if duration_s <= 0.0:
        return p, v
    m, cg = model.mass_cg(landing_impulse_ns)
    n = max(1, math.ceil(duration_s / dt_s))
    h = duration_s / n
    g = np.array([0.0, 0.0, -G])
    for _ in range(n):
        a1 = g + model.aero_force_n(v, axis_n, p[2], cg) / m
        vm = v + 0.5 * h * a1
        pm = p + 0.5 * h * v
        a2 = g + model.aero_force_n(vm, axis_n, pm[2], cg) / m
        p = p + h * vm
        v = v + h * a2
    return p, v


def coast_tumble(
    model: GuidanceModel, p_n, v_n, axis_n, omega_n, duration_s: float, landing_impulse_ns: float = 0.0, dt_s=0.02
):
    """:func:`coast` with the attitude free: the body axis turns under the aerodynamic moment (the weathervane to a
    tail-first fall and its damping, still air) at the transverse inertia; ``(p, v, axis, omega)`` after
    ``duration_s`` (RK2; the roll about the axis is dropped). The coast after the ascent burnout tumbles and
    rocks, so the attitude a burn lights in is not the attitude it is decided in."""
    p = np.array(p_n, dtype=float)
    v = np.array(v_n, dtype=float)
    r = np.array(axis_n, dtype=float)
    r /= np.linalg.norm(r)
    w = np.array(omega_n, dtype=float)
    w -= float(np.dot(w, r)) * r
    if duration_s <= 0.0:
        return p, v, r, w
    m, cg = model.mass_cg(landing_impulse_ns)
    it = model.transverse_inertia(landing_impulse_ns)
    n = max(1, math.ceil(duration_s / dt_s))
    h = duration_s / n
    g = np.array([0.0, 0.0, -G])

    def rates(p, v, r, w):
        f = model.aero_wrench_n(v, r, w, p[2], cg)
        mom = f[3:] - float(np.dot(f[3:], r)) * r
        return v, g + f[:3] / m, np.cross(w, r), mom / it

    for _ in range(n):
        k1 = rates(p, v, r, w)
        rm = r + 0.5 * h * k1[2]
        rm /= np.linalg.norm(rm)
        k2 = rates(p + 0.5 * h * k1[0], v + 0.5 * h * k1[1], rm, w + 0.5 * h * k1[3])
        p = p + h * k2[0]
        v = v + h * k2[1]
        r = r + h * k2[2]
        r /= np.linalg.norm(r)
        w = w + h * k2[3]
        w -= float(np.dot(w, r)) * r
    return p, v, r, w


class LandingOptimizer:
    """The convexified §5.2 problem, built once (cvxpy, DPP), solved by Clarabel on every replan."""

    def __init__(self, model: GuidanceModel, cfg: TrajectoryConfig | None = None):
        import cvxpy as cp

        self.model = model
        self.cfg = cfg or TrajectoryConfig()
        n = self.cfg.nodes
        self.n = n
        P = {
            "x0": cp.Parameter(6, name="x0"),
            "A": cp.Parameter(n, nonneg=True, name="A"),
            "invA": cp.Parameter(n, nonneg=True, name="invA"),
            "zmin": cp.Parameter(n, name="zmin"),  # the least vertical thrust (A cos of the largest tilt)
            "dt": cp.Parameter(n, nonneg=True, name="dt"),  # interval lengths (finer near burnout)
            "dw": cp.Parameter((n, 3), name="dw"),  # dt * w0_k (gravity + aero upright)
            "dp": cp.Parameter((n, 3), name="dp"),  # dt^2/2 * w0_k
            "Cv": cp.Parameter((n, 3), name="Cv"),  # dt * (1 + c_k): thrust plus its aero coupling, per axis
            "Cp": cp.Parameter((n, 3), name="Cp"),  # dt^2/2 * (1 + c_k)
            "rate": cp.Parameter(max(n - 1, 1), nonneg=True, name="rate"),
            "tilt_rate": cp.Parameter(max(n - 1, 1), nonneg=True, name="tilt_rate"),
            "floor": cp.Parameter(
                n + 1, name="floor"
            ),  # per node: feet on the ground, plus the tilt margin while tilted
            "end_floor": cp.Parameter(name="end_floor"),
            "pad": cp.Parameter(2, name="pad"),
            "sqdt": cp.Parameter(n, nonneg=True, name="sqdt"),
            "Asq": cp.Parameter(n, name="Asq"),  # A_k sqrt(dt_k)
        }
        # the attitude loop's lag (lag_s > 0) is built in only when asked: it adds a command per node and its cone
        self._lag = self.cfg.lag_s > 0.0
        if self._lag:
            P["cmin"] = cp.Parameter(
                n, name="cmin"
            )  # the commanded direction's least vertical share (cos of the largest tilt)
            P["lag_end"] = cp.Parameter(
                n, nonneg=True, name="lag_end"
            )  # exp(-dt/τ): the realised vertical share carried over
            P["lag_end_c"] = cp.Parameter(n, nonneg=True, name="lag_end_c")  # 1 - lag_end
            P["lag_mean"] = cp.Parameter(
                n, nonneg=True, name="lag_mean"
            )  # τ/dt (1 - exp(-dt/τ)): its interval mean's carry-over
            P["lag_mean_c"] = cp.Parameter(n, nonneg=True, name="lag_mean_c")  # 1 - lag_mean
            P["z_now"] = cp.Parameter(name="z_now")  # the realised vertical share now (cos of the axis' tilt)
        self.P = P
        p = cp.Variable((n + 1, 3))
        v = cp.Variable((n + 1, 3))
        a = cp.Variable((n, 3))
        s = cp.Variable(n + 1, nonneg=True)
        self._vars = (p, v, a, s)
        cons = [p[0] == P["x0"][:3], v[0] == P["x0"][3:]]
        cons += [v[1:] == v[:-1] + cp.multiply(P["Cv"], a) + P["dw"]]
        cons += [p[1:] == p[:-1] + cp.multiply(P["dt"][:, None], v[:-1]) + cp.multiply(P["Cp"], a) + P["dp"]]
        cons += [cp.norm(a, 2, axis=1) <= P["A"]]
        dirs = cp.multiply(P["invA"][:, None], a)  # realised mean direction (scaled by tightness)
        if self._lag:
            # the attitude loop's lag (first order, τ = lag_s) on the vertical share: the realised mean follows the
            # commanded one from where the axis is now; a solve without ``lag`` sets lag_* = 0 (realised = command)
            cmd = cp.Variable((n, 3))  # commanded mean directions (scaled by tightness)
            zs = cp.Variable(n + 1)  # the realised vertical share at the nodes
            self._cmd = cmd
            cons += [cp.norm(cmd, 2, axis=1) <= 1.0, cmd[:, 2] >= P["cmin"], dirs[:, :2] == cmd[:, :2]]
            cons += [zs[0] == P["z_now"]]
            cons += [zs[1:] == cp.multiply(P["lag_end"], zs[:-1]) + cp.multiply(P["lag_end_c"], cmd[:, 2])]
            cons += [dirs[:, 2] == cp.multiply(P["lag_mean"], zs[:-1]) + cp.multiply(P["lag_mean_c"], cmd[:, 2])]
        else:
            cmd = dirs
            cons += [a[:, 2] >= P["zmin"]]
        if n > 1:
            cons += [cp.norm(cmd[1:] - cmd[:-1], 2, axis=1) <= P["rate"]]
            # the realised tilt cannot change faster than the attitude loop turns the vehicle: a coning mean keeps
            # its direction while its tilt changes, so eq. 56 on the mean does not bound it; bound the shed
            # 1 - a_z/A = 1 - cos θ instead (|d(1 - cos θ)/dt| <= sin θ_max ω_tilt)
            cons += [cp.abs(cmd[1:, 2] - cmd[:-1, 2]) <= P["tilt_rate"]]
        cons += [p[1:n, 2] + s[1:n] >= P["floor"][1:n], p[n, 2] + s[n] >= P["end_floor"]]
        c = self.cfg
        obj = (
            cp.sum_squares(v[n])
            + 2.0 * G * (p[n, 2] - P["end_floor"])
            + c.pad_weight_1_s2 * cp.sum_squares(p[n, :2] - P["pad"])
            + c.ground_penalty_m_s2 * cp.sum(s)
        )
        # the touchdown speed squared above the limit costs extra: the pad term trades touchdown speed for miss
        # distance, and past the legs' limit that trade loses the landing (a shortfall burn steering 8 m to the pad
        # touched down 0.3 m/s harder than it needed)
        td2 = cp.sum_squares(v[n]) + 2.0 * G * (p[n, 2] - P["end_floor"] + c.aim_height_m)  # onto the feet
        obj = obj + c.speed_limit_weight * cp.pos(td2 - c.speed_limit_m_s**2)
        if n > 1:
            obj = obj + c.smooth_weight_s2 * cp.sum_squares(a[1:] - a[:-1])
        # the vertical thrust given up to tilt or coning, squared and spread over the burn: shed what must be shed,
        # evenly (coning at a small tilt is what the attitude loop can follow)
        obj = obj + c.shed_weight_s3 * cp.sum_squares(P["Asq"] - cp.multiply(P["sqdt"], a[:, 2]))
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        assert self.problem.is_dcp(dpp=True)
        self._prev: BurnPlan | None = None
        self.solve_times_s: list[float] = []

    def _grid(self, t0: float, span: float) -> np.ndarray:
        """Node times: half the intervals over the last ``end_window_s`` (where the vehicle stops just above the
        ground and a dip between nodes would be a contact before burnout), the rest over the time before."""
        n = self.n
        w = self.cfg.end_window_s
        n_end = n // 2
        if span <= w * 1.5 or n < 4:
            return t0 + span * np.arange(n + 1) / n
        t_w = t0 + span - w
        head = t0 + (span - w) * np.arange(n - n_end) / (n - n_end)
        tail = t_w + w * np.arange(n_end + 1) / n_end
        return np.r_[head, tail]

    def _position_hold(self, tau: np.ndarray, dt: np.ndarray, sub: int = 16) -> np.ndarray:
        """Per interval, ``∫ (τ_k+1 - s) T(s) ds / (I_k dt_k / 2)`` (midpoint rule on ``sub`` points): the factor
        by which the thrust's own shape moves the position more or less than its mean held over the interval."""
        s = tau[:-1, None] + dt[:, None] * (np.arange(sub) + 0.5) / sub
        f = np.asarray(self.model.landing_thrust(s), dtype=float)
        tot = f.sum(axis=1)
        moment = ((tau[1:, None] - s) * f).sum(axis=1)
        ok = tot > 1e-9
        out = np.ones(len(dt))
        out[ok] = moment[ok] / (0.5 * dt[ok] * tot[ok])
        return out

    def _vertical_profile(self, tn, imp, A, p0_n, v0_n):
        """Velocities (N+1, 3) and heights (N+1,) of an upright full-thrust burn over the nodes (explicit midpoint
        per interval, upright aerodynamics): the reference the first solve linearises the aerodynamics on."""
        m_ = self.model
        v = np.array(v0_n, dtype=float)
        z = float(np.asarray(p0_n, dtype=float)[2])
        vs, zs = [v.copy()], [z]
        for k in range(len(A)):
            dt = tn[k + 1] - tn[k]
            mk, cgk = m_.mass_cg(float(0.5 * (imp[k] + imp[k + 1])))
            acc = np.array([0.0, 0.0, A[k] - G]) + m_.aero_force_n(v, _UP3, z, cgk) / mk
            vm = v + 0.5 * dt * acc
            acc = np.array([0.0, 0.0, A[k] - G]) + m_.aero_force_n(vm, _UP3, z + 0.5 * dt * v[2], cgk) / mk
            z += dt * vm[2]
            v = v + dt * acc
            vs.append(v.copy())
            zs.append(z)
        return np.array(vs), np.array(zs)

    # -- one solve ---------------------------------------------------------------------------------------
    def solve(
        self,
        t_now_s: float,
        t_ignition_s: float,
        p0_n,
        v0_n,
        axis_n,
        scale: float = 1.0,
        pad_xy=(0.0, 0.0),
        warm: BurnPlan | None = None,
        disturbance_n=(0.0, 0.0, 0.0),
        swing=None,
        lag: bool = False,
        margin: float = 0.0,
        margin_s: float = math.inf,
        upright_gain: float = 1.0,
        max_tilt_rad: float | None = None,
    ) -> BurnPlan:
        """Plan the rest of the burn from the state ``(p0, v0)`` at ``t_now_s`` (``t_now_s >= t_ignition_s``; for a
        start before ignition, coast to it first with :func:`coast`).

        ``axis_n`` is the current thrust direction (body z); ``warm`` the previous plan (its velocities and tilts
        give the aerodynamic force of this pass); ``disturbance_n`` an acceleration (m/s², n) the model misses, as
        the guidance measures it, added over the whole horizon. ``lag``: the thrust's tilt follows the commanded one
        with the loop's lag ``lag_s`` from where ``axis_n`` points now (off while a ``swing`` from the slew model
        already carries the axis); the plan's ``c_n`` are then the commands, its ``a_n`` what they realise.
        ``margin``: the intervals of the first ``margin_s`` after ignition (and before the upright end) take the
        motor this much weaker: a reserve of vertical thrust that the realisation's over-shedding there (a tumbling
        ignition, the first cone overshooting its command) can spend, and the later plans shed if it is not spent.
        ``upright_gain``: the upright end's intervals take the motor this much stronger than ``scale`` (the thrust
        estimator's magnitude read over its axial read: upright, the gimbal has no turn to make and the whole thrust
        is along the axis). ``max_tilt_rad``: the tilt bound of this solve (default the config's ``max_tilt_rad``)."""
        import cvxpy as cp

        m_ = self.model
        c = self.cfg
        tilt_max = c.max_tilt_rad if max_tilt_rad is None else float(max_tilt_rad)
        if not 0.0 <= tilt_max < 0.5 * math.pi:
            raise ValueError(f"LandingOptimizer.solve: max_tilt_rad {tilt_max!r} is outside [0, pi/2)")
        n = self.n
        t_bo = t_ignition_s + m_.landing_burn_s
        t0 = max(t_now_s, t_ignition_s)
        span = max(t_bo - t0, 1e-3)
        tn = self._grid(t0, span)
        dt = np.diff(tn)
        tau = tn - t_ignition_s
        imp = m_.landing_impulse(tau, 1.0)
        mass_cg = np.array([m_.mass_cg(float(0.5 * (imp[k] + imp[k + 1]))) for k in range(n)])
        mass = mass_cg[:, 0]
        _m_end, cg_end = m_.mass_cg(float(imp[-1]))
        A = scale * np.diff(imp) / dt / mass
        A = np.maximum(A, 1e-6)
        # the thrust is not constant over an interval (the F15 peaks at 0.39 s): its first moment, not dt²/2 times
        # its mean, moves the position. hold_k = ∫ (t_k+1 - s) T(s) ds / (T_mean,k dt²/2), 1 for a flat curve
        hold = self._position_hold(tau, dt)
        upright = tn[1:] > t_bo - c.upright_s - 1e-9
        if margin > 0.0:  # the first margin_s of the burn (``margin``: the motor's share taken away there)
            early = 0.5 * (tau[1:] + tau[:-1]) < margin_s
            A = np.where(early & ~upright, A * (1.0 - margin), A)
        if upright_gain != 1.0:
            if not 0.5 < upright_gain < 2.0:
                raise ValueError(f"LandingOptimizer.solve: upright_gain {upright_gain!r} is outside (0.5, 2)")
            A = np.where(upright, A * upright_gain, A)
        # upright: within a small cone about the vertical (the legs take a few degrees at contact), which leaves the
        # last part of the burn the authority to null the horizontal velocity the return to upright leaves behind
        zmin = np.where(upright, A * math.cos(c.upright_tilt_rad), A * math.cos(tilt_max))
        if c.taper_s > 0.0:
            # the tilt bound tapers to upright over taper_s before the upright end: the attitude loop follows a ramp
            # down more closely than a late step back to upright, which lags and loses vertical thrust where
            # nothing can make it up (a thrust that only sheds cannot recover height)
            ramp = tilt_max * np.clip((t_bo - c.upright_s - tn[1:]) / c.taper_s, 0.0, 1.0)
            zmin = np.maximum(zmin, A * np.cos(np.maximum(ramp, c.upright_tilt_rad)))
        # aerodynamics, affine in the thrust direction, along the previous plan's velocities (or the current one)
        w0 = np.tile([0.0, 0.0, -G], (n, 1))
        coef = np.zeros((n, 3))
        if warm is not None and warm.ok:
            ref_t, ref_v, ref_z = warm.t_s, warm.v_n, warm.p_n[:, 2]
        else:  # no plan yet: the vertical burn's own profile (upright, full thrust, the upright aero)
            ref_t, ref_v, ref_z = tn, *self._vertical_profile(tn, imp, A, p0_n, v0_n)
        tm = 0.5 * (tn[1:] + tn[:-1])
        v_mid = np.column_stack([np.interp(tm, ref_t, ref_v[:, j]) for j in range(3)])
        z_mid = np.interp(tm, ref_t, ref_z)
        for k in range(n):
            mk, cgk = mass_cg[k]
            f0, kappa, lam = m_.aero_tilt_model(v_mid[k], float(z_mid[k]), float(cgk))
            w0[k] += (f0 + np.array([0.0, 0.0, kappa])) / mk + np.asarray(disturbance_n, dtype=float)
            # f_aero = f0 + kappa (1 - a_z / A) e_z - lam a_xy / A
            coef[k] = [-lam / (mk * A[k]), -lam / (mk * A[k]), -kappa / (mk * A[k])]
        P = self.P
        _assign(P["x0"], np.r_[np.asarray(p0_n, float), np.asarray(v0_n, float)])
        _assign(P["A"], A)
        _assign(P["invA"], 1.0 / A)
        tau = c.lag_s if lag and self._lag else 0.0
        if self._lag:
            _assign(P["cmin"], zmin / A)
            e = np.exp(-dt / tau) if tau > 0.0 else np.zeros(n)
            mlag = tau / dt * (1.0 - e) if tau > 0.0 else np.zeros(n)
            _assign(P["lag_end"], e)
            _assign(P["lag_end_c"], 1.0 - e)
            _assign(P["lag_mean"], mlag)
            _assign(P["lag_mean_c"], 1.0 - mlag)
            ax_n = np.asarray(axis_n, dtype=float)
            _assign(P["z_now"], float(np.clip(ax_n[2] / max(np.linalg.norm(ax_n), 1e-12), -1.0, 1.0)))
        else:
            _assign(P["zmin"], zmin)
        _assign(P["dt"], dt)
        sw = np.zeros((n, 3)) if swing is None else np.asarray(swing(tn, A), dtype=float)
        _assign(P["dw"], dt[:, None] * w0 + sw)
        _assign(P["dp"], 0.5 * (dt * dt)[:, None] * w0 + 0.5 * dt[:, None] * sw)
        _assign(P["Cv"], dt[:, None] * (1.0 + coef))
        _assign(P["Cp"], 0.5 * (dt * dt * hold)[:, None] * (1.0 + coef))
        dt_mid = 0.5 * (dt[1:] + dt[:-1]) if n > 1 else dt
        _assign(P["rate"], c.max_turn_rate_rad_s * dt_mid)
        _assign(P["tilt_rate"], math.sin(tilt_max) * c.max_tilt_rate_rad_s * dt_mid)
        floor = m_.standing_cg_height(cg_end)
        # a tilted vehicle reaches the ground first with a foot R sin(tilt) lower: keep that clear while the plan
        # may tilt (the last nodes are upright)
        tilt_margin = m_.feet_radius_m * math.sin(tilt_max)
        up_margin = m_.feet_radius_m * math.sin(c.upright_tilt_rad)
        up_node = np.r_[False, upright]
        # and a margin for what the plan cannot know (the attitude loop's lag returning upright, gimbal losses)
        _assign(P["floor"], floor + c.floor_margin_m + np.where(up_node, up_margin, tilt_margin))
        _assign(P["end_floor"], floor + c.aim_height_m)
        _assign(P["pad"], np.asarray(pad_xy, dtype=float))
        _assign(P["sqdt"], np.sqrt(dt))
        _assign(P["Asq"], A * np.sqrt(dt))
        t_start = time.perf_counter()
        if not all(q.value is None or np.all(np.isfinite(q.value)) for q in P.values()):
            status = "nonfinite_input"  # a NaN state or model value: a failed solve (the last good plan flies on)
        else:
            try:
                with warnings.catch_warnings():  # "inaccurate" is reported in the status (and accepted)
                    warnings.simplefilter("ignore", UserWarning)
                    self.problem.solve(solver=cp.CLARABEL, warm_start=False)
                status = self.problem.status
            except cp.error.SolverError:
                status = "solver_error"
        dt_solve = time.perf_counter() - t_start
        self.solve_times_s.append(dt_solve)
        p, v, a, s = self._vars
        if status not in ("optimal", "optimal_inaccurate") or a.value is None:
            nan = np.full((n + 1, 3), np.nan)
            return BurnPlan(tn, nan, nan, np.full((n, 3), np.nan), A, math.inf, math.inf, status, dt_solve)
        vN = v.value[n]
        zN = float(p.value[n, 2])
        td2 = float(vN @ vN) + 2.0 * G * max(zN - floor, 0.0)  # the fall after burnout onto the feet
        tight = np.linalg.norm(a.value, axis=1) / A
        c_n = A[:, None] * self._cmd.value if tau > 0.0 else None
        return BurnPlan(
            tn,
            p.value.copy(),
            v.value.copy(),
            a.value.copy(),
            A,
            float(self.problem.value),
            math.sqrt(max(td2, 0.0)),
            status,
            dt_solve,
            float(np.max(s.value)),
            tight,
            c_n,
        )


def _axis_from(a: np.ndarray, tilt_cos: float) -> np.ndarray:
    """The instantaneous thrust axis of a realised mean ``a``: tilt ``acos(tilt_cos)`` toward ``a_xy``."""
    s = math.sqrt(max(0.0, 1.0 - tilt_cos * tilt_cos))
    h = float(np.hypot(a[0], a[1]))
    if h < 1e-9:
        return np.array([s, 0.0, tilt_cos])
    return np.array([s * a[0] / h, s * a[1] / h, tilt_cos])


@njit(cache=True)
def _follower_step(st, ux, uy, uz, wux, wuy, wuz, kp, kd, alpha_max, dt_s):
    """:meth:`AxisFollower.step` on its state ``st = [r (3), w (3), settled, alpha (3)]`` (updated in place; alpha is
    the angular acceleration of the tick, across the axis); returns the axis over the tick. Compiled: the swing
    prediction runs it every tick of every prediction."""
    rx, ry, rz = st[0], st[1], st[2]
    wx, wy, wz = st[3], st[4], st[5]
    cx, cy, cz = ry * uz - rz * uy, rz * ux - rx * uz, rx * uy - ry * ux
    sn = math.sqrt(cx * cx + cy * cy + cz * cz)
    c = rx * ux + ry * uy + rz * uz
    ang = math.atan2(sn, c)
    if sn > 1e-9:
        ex, ey, ez = ang * cx / sn, ang * cy / sn, ang * cz / sn
    elif c < 0.0:  # pointing opposite: turn about any axis across it
        if abs(rx) < 0.9:
            px, py, pz = 0.0, rz, -ry
        else:
            px, py, pz = -rz, 0.0, rx
        pn = math.sqrt(px * px + py * py + pz * pz)
        ex, ey, ez = math.pi * px / pn, math.pi * py / pn, math.pi * pz / pn
    else:
        ex = ey = ez = 0.0
    dwx, dwy, dwz = wux - wx, wuy - wy, wuz - wz
    alx = kp * ex + kd * dwx
    aly = kp * ey + kd * dwy
    alz = kp * ez + kd * dwz
    # only the part across the axis turns it
    d = alx * rx + aly * ry + alz * rz
    alx, aly, alz = alx - d * rx, aly - d * ry, alz - d * rz
    an = math.sqrt(alx * alx + aly * aly + alz * alz)
    if an > alpha_max:
        k = alpha_max / an if an > 0.0 else 0.0
        alx, aly, alz = k * alx, k * aly, k * alz
    # the axis over the tick: turned at the mean rate (exact rotation about the rate's direction)
    mx, my, mz = wx + 0.5 * dt_s * alx, wy + 0.5 * dt_s * aly, wz + 0.5 * dt_s * alz
    wx, wy, wz = wx + dt_s * alx, wy + dt_s * aly, wz + dt_s * alz
    wm = math.sqrt(mx * mx + my * my + mz * mz)
    if wm > 1e-12:
        th = wm * dt_s
        kx, ky, kz = mx / wm, my / wm, mz / wm
        kr = kx * rx + ky * ry + kz * rz
        kcx, kcy, kcz = ky * rz - kz * ry, kz * rx - kx * rz, kx * ry - ky * rx
        ct, s_ = math.cos(th), math.sin(th)
        rx, ry, rz = (
            rx * ct + kcx * s_ + kx * kr * (1.0 - ct),
            ry * ct + kcy * s_ + ky * kr * (1.0 - ct),
            rz * ct + kcz * s_ + kz * kr * (1.0 - ct),
        )
        n = math.sqrt(rx * rx + ry * ry + rz * rz)
        rx, ry, rz = rx / n, ry / n, rz / n
    d = wx * rx + wy * ry + wz * rz
    st[0], st[1], st[2] = rx, ry, rz
    st[3], st[4], st[5] = wx - d * rx, wy - d * ry, wz - d * rz
    st[7], st[8], st[9] = alx, aly, alz
    rel = math.sqrt(dwx * dwx + dwy * dwy + dwz * dwz)
    st[6] = 1.0 if (alpha_max > 0.0 and ang < 0.01 and rel < 0.05) else 0.0
    return rx, ry, rz


class AxisFollower:
    """The attitude loop as the plans see it: the body (thrust) axis ``r`` turns toward the commanded direction ``u``
    like a PD loop (natural frequency ``wn``, damping ``zeta``, the command's own rate fed forward) whose angular
    acceleration is bounded by the gimbal's authority, 0 before ignition (the axis then turns freely at its rate).
    Roll about the axis does not move it and is dropped. The step is compiled (:func:`_follower_step`): it runs per
    tick inside every prediction.

    A tumbling descent lights the motor at whatever attitude the coast left: 30-50 deg and 5 rad/s in a 3 m/s wind,
    or nose down. The thrust then pushes along that axis until the loop has turned it, which a plan of directions
    chosen at will does not see."""

    def __init__(self, axis_n, omega_n, wn_rad_s: float = 10.0, zeta: float = 0.8):
        r = np.asarray(axis_n, dtype=float)
        r = r / np.linalg.norm(r)
        w = np.asarray(omega_n, dtype=float)
        w = w - float(np.dot(w, r)) * r
        self.state = np.array([r[0], r[1], r[2], w[0], w[1], w[2], 0.0, 0.0, 0.0, 0.0])
        self.kp = wn_rad_s * wn_rad_s
        self.kd = 2.0 * zeta * wn_rad_s

    def __copy__(self) -> AxisFollower:
        new = object.__new__(AxisFollower)
        new.state, new.kp, new.kd = self.state.copy(), self.kp, self.kd
        return new

    @property
    def r(self) -> tuple[float, float, float]:
        return float(self.state[0]), float(self.state[1]), float(self.state[2])

    @property
    def w(self) -> tuple[float, float, float]:
        return float(self.state[3]), float(self.state[4]), float(self.state[5])

    @property
    def settled(self) -> bool:
        return bool(self.state[6])

    @property
    def alpha(self) -> tuple[float, float, float]:
        """The angular acceleration of the last step (rad/s², n, across the axis)."""
        return float(self.state[7]), float(self.state[8]), float(self.state[9])

    def step(self, u, w_u, alpha_max: float, dt_s: float):
        """Advance one tick toward the unit direction ``u`` (turning at ``w_u``); returns the axis over the tick."""
        return _follower_step(
            self.state,
            float(u[0]),
            float(u[1]),
            float(u[2]),
            float(w_u[0]),
            float(w_u[1]),
            float(w_u[2]),
            self.kp,
            self.kd,
            float(alpha_max),
            float(dt_s),
        )


# the realiser's state vector (ConingRealiser._st)
_PHI, _TILT, _LAG, _ACTIVE, _HAS_LAST, _LAST_PHI, _CMD_TILT, _HAS_CMD, _TIGHT_N = range(9)
_REALISER_STATE = 9  # its length: the compiled steps index it unchecked


@njit(cache=True)
def _realiser_step(st, ax, ay, az, a_max, dt_s, cx, cy, cz, rate, tight_tol, lead_s, tilt_rate, down_rate, hold):
    """:meth:`ConingRealiser.direction` on scalars and the state ``st`` (updated in place): ``(u, u_dot_xy, tilt,
    rho)`` flattened. Compiled: the prediction runs it ~170 times per replan."""
    cur_tilt = math.acos(min(max(cz, -1.0), 1.0))
    amag = math.sqrt(ax * ax + ay * ay + az * az)
    if a_max <= 1e-9 or amag <= 1e-12:
        st[_ACTIVE] = 0.0
        st[_HAS_CMD] = 0.0
        st[_TILT] = cur_tilt
        return 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    cos_t = min(max(az / a_max, -1.0), 1.0)
    target_tilt = math.acos(cos_t)
    h = math.sqrt(ax * ax + ay * ay)
    tight = amag / a_max >= tight_tol or math.sin(target_tilt) < 1e-6
    if tight and st[_ACTIVE] != 0.0 and st[_TIGHT_N] < hold and math.sin(target_tilt) >= 1e-6:
        # a cone running and a tight mean for fewer than ``hold`` ticks: the sweep goes on with rho -> 1 (its
        # azimuth dwells toward the mean's), so a plan that turns tight for a tick does not flip the command
        st[_TIGHT_N] += 1.0
        tight = False
    elif not tight:
        st[_TIGHT_N] = 0.0
    if tight:
        st[_ACTIVE] = 0.0
        st[_TIGHT_N] = 0.0
        st[_TILT] = cur_tilt
        ux, uy, uz = ax / amag, ay / amag, az / amag
        tl = math.acos(min(max(uz, -1.0), 1.0))
        if down_rate > 0.0 and st[_HAS_CMD] != 0.0 and tl < st[_CMD_TILT] - down_rate * dt_s:
            # back toward upright no faster than down_rate from the last commanded tilt, along this azimuth
            tl = st[_CMD_TILT] - down_rate * dt_s
            hh = math.sqrt(ux * ux + uy * uy)
            if hh > 1e-9:
                ux, uy = math.sin(tl) * ux / hh, math.sin(tl) * uy / hh
            elif cx * cx + cy * cy > 1e-12:
                hc = math.sqrt(cx * cx + cy * cy)
                ux, uy = math.sin(tl) * cx / hc, math.sin(tl) * cy / hc
            uz = math.cos(tl)
        st[_CMD_TILT] = tl
        st[_HAS_CMD] = 1.0
        return ux, uy, uz, 0.0, 0.0, tl, 1.0
    rho = min(1.0, h / (a_max * math.sin(target_tilt)))
    phi0 = math.atan2(ay, ax) if h > 1e-12 else 0.0
    if st[_ACTIVE] == 0.0:
        # start the sweep from the current azimuth and tilt of the thrust axis (no jump)
        st[_PHI] = math.atan2(cy, cx) if cx * cx + cy * cy > 1e-12 else phi0
        st[_TILT] = cur_tilt
        st[_LAG] = 0.0
        st[_HAS_LAST] = 0.0
        st[_ACTIVE] = 1.0
    # the loop's azimuth lag: commanded (last tick) minus measured, low-passed over ~0.2 s
    if st[_HAS_LAST] != 0.0 and cur_tilt > 0.05:
        meas = math.atan2(cy, cx)
        err = (st[_LAST_PHI] - meas + math.pi) % (2.0 * math.pi) - math.pi
        st[_LAG] += (min(max(err, -1.0), 1.0) - st[_LAG]) * min(1.0, dt_s / 0.2)
    # into the cone at the slew rate (a step would saturate the gimbal and overshoot); back toward upright at
    # once: a tumbling ignition starts the burn at up to 70 deg, and every tick spent there loses vertical thrust
    st[_TILT] = min(st[_TILT] + tilt_rate * dt_s, target_tilt)
    if down_rate > 0.0 and st[_HAS_CMD] != 0.0:
        st[_TILT] = max(st[_TILT], min(st[_CMD_TILT], st[_TILT] + tilt_rate * dt_s) - down_rate * dt_s)
    st[_CMD_TILT] = st[_TILT]
    st[_HAS_CMD] = 1.0
    s = math.sin(st[_TILT])
    kappa = 2.0 * rho / (1.0 + rho * rho)
    phidot = rate * (1.0 - kappa * math.cos(st[_PHI] - phi0))
    st[_PHI] = (st[_PHI] + phidot * dt_s + math.pi) % (2.0 * math.pi) - math.pi
    ph = st[_PHI] + phidot * lead_s + max(st[_LAG], 0.0)  # ahead by the loop's lag
    st[_LAST_PHI] = ph
    st[_HAS_LAST] = 1.0
    cph, sph = math.cos(ph), math.sin(ph)
    return s * cph, s * sph, math.cos(st[_TILT]), -s * sph * phidot, s * cph * phidot, st[_TILT], rho


@njit(cache=True)
def _predict_swing(
    st,
    rate,
    tight_tol,
    lead_s,
    tilt_rate,
    down_rate,
    hold,
    a_n,
    a_max,
    t,
    kout,
    tn0,
    dt_s,
    cx,
    cy,
    cz,
    fol,
    kp,
    kd,
    mode,
    factor,
    t_ig,
    scale,
    time_s,
    thrust_n,
    cum_impulse_ns,
    ascent_impulse_ns,
    mp,
    gimbal_sin,
    pivot_m,
    constant,
    gimbal_loss,
    nout,
    shares,
):
    """The loop of :meth:`ConingRealiser.predict_swing`, compiled. ``fol`` is the follower's state (its entry 6
    < 0: none); ``mode`` 0 bounds its angular acceleration by ``constant``, 1 by ``factor`` times
    :func:`turn_authority_at`. With ``gimbal_loss`` (mode 1) the follower runs to the end (it is not dropped once
    settled) and the thrust is turned off the axis by the deflection that drives its angular acceleration;
    ``shares[i]`` gets step i's axial share ``cos δ`` (1 where nothing deflects it)."""
    out = np.zeros((nout, 3))
    following = fol[6] >= 0.0
    have_prev = False
    px = py = pz = 0.0
    for i in range(len(t)):
        ax, ay, az = a_n[i, 0], a_n[i, 1], a_n[i, 2]
        am = a_max[i]
        ux, uy, uz, _dx, _dy, _tl, _rho = _realiser_step(
            st, ax, ay, az, am, dt_s, cx, cy, cz, rate, tight_tol, lead_s, tilt_rate, down_rate, hold
        )
        if st[_ACTIVE] != 0.0:  # the loop follows the sweep itself, not the lead it is commanded with
            s_ = math.sin(st[_TILT])
            rx, ry, rz = s_ * math.cos(st[_PHI]), s_ * math.sin(st[_PHI]), math.cos(st[_TILT])
        else:
            rx, ry, rz = ux, uy, uz
        if following:
            # the commanded direction's own rate (a cone turns it), fed forward as the loop does
            if have_prev:
                wx, wy, wz = (py * rz - pz * ry) / dt_s, (pz * rx - px * rz) / dt_s, (px * ry - py * rx) / dt_s
            else:
                wx = wy = wz = 0.0
            have_prev = True
            px, py, pz = rx, ry, rz
            full = 0.0
            if mode == 0:
                alpha = constant
            else:
                full = turn_authority_at(
                    t[i] - t_ig, scale, time_s, thrust_n, cum_impulse_ns, ascent_impulse_ns, mp, gimbal_sin, pivot_m
                )
                alpha = factor * full
            rx, ry, rz = _follower_step(fol, rx, ry, rz, wx, wy, wz, kp, kd, alpha, dt_s)
            if fol[6] != 0.0 and not gimbal_loss:
                following = False
            ux, uy, uz = rx, ry, rz
            if gimbal_loss and full > 0.0:
                # the thrust that turns the axis is not along it: I r'' = -T l sin δ e (the pivot aft of the CG),
                # so the thrust leans by δ against the axis' angular acceleration alpha x r, sin δ = |alpha| I /
                # (T l), at most the gimbal's limit; the axial part is T cos δ
                gx, gy, gz = fol[7], fol[8], fol[9]
                ga = math.sqrt(gx * gx + gy * gy + gz * gz)
                if ga > 1e-9:
                    sd = gimbal_sin * min(ga / full, 1.0)
                    cd = math.sqrt(max(1.0 - sd * sd, 0.0))
                    shares[i] = cd
                    # alpha x r / |alpha| (alpha is across r, so the product is a unit vector)
                    ex = (gy * rz - gz * ry) / ga
                    ey = (gz * rx - gx * rz) / ga
                    ez = (gx * ry - gy * rx) / ga
                    rx, ry, rz = cd * rx - sd * ex, cd * ry - sd * ey, cd * rz - sd * ez
        if t[i] + 0.5 * dt_s < tn0:  # before the first node (the ignition delay): no thrust, no interval
            cx, cy, cz = ux, uy, uz
            continue
        k = kout[i]
        out[k, 0] += dt_s * (am * rx - ax)
        out[k, 1] += dt_s * (am * ry - ay)
        out[k, 2] += dt_s * (am * rz - az)
        cx, cy, cz = ux, uy, uz
    return out


class ConingRealiser:
    """Turns a mean thrust acceleration into the instantaneous thrust direction to fly (see the module docstring).

    For the mean ``a`` with bound ``A``: the tilt is ``θ = acos(a_z / A)``, and the azimuth obeys
    ``φ' = Ω (1 - κ cos(φ - φ_0))`` with ``φ_0`` the azimuth of ``a_xy``: its stationary distribution has mean
    resultant length ``ρ = (1 - sqrt(1 - κ²)) / κ`` toward ``φ_0``, so ``κ = 2ρ / (1 + ρ²)`` gives the mean
    ``A sin θ ρ`` horizontally (``ρ = |a_xy| / (A sin θ)``; ``ρ -> 1`` dwells at ``φ_0``: a plain tilt).

    The attitude loop follows with a lag: the commanded tilt grows toward its target at ``tilt_rate_rad_s`` at most
    (a step would saturate the gimbal and overshoot) and returns toward upright at once, and the azimuth is
    commanded ahead of the plan by the lag the loop shows (the measured azimuth of the thrust axis behind the
    commanded one, low-passed, plus ``lead_s``). The law is compiled (:func:`_realiser_step`); its state is ``_st``.
    """

    def __init__(
        self,
        cone_rate_rad_s: float,
        tight_tol: float = 0.995,
        lead_s: float = 0.0,
        tilt_rate_rad_s: float = 1.0,
        return_rate_rad_s: float = 0.0,
        hold_ticks: int = 0,
    ):
        self.rate = float(cone_rate_rad_s)
        self.tight_tol = float(tight_tol)
        self.lead_s = float(lead_s)
        self.tilt_rate = float(tilt_rate_rad_s)
        self.down_rate = float(return_rate_rad_s)
        if hold_ticks < 0:
            raise ValueError(f"ConingRealiser: hold_ticks must be >= 0, not {hold_ticks!r}")
        self.hold = float(hold_ticks)
        self._st = np.zeros(_REALISER_STATE)
        self.last_shares: tuple[float, np.ndarray] = (math.nan, np.ones(0))

    state_size = _REALISER_STATE

    def _checked_state(self) -> np.ndarray:
        """The state, refused by name if it is not this law's (a replayed or hand-made one of another length would
        have the compiled step write past its end)."""
        st = self._st
        if not isinstance(st, np.ndarray) or st.shape != (_REALISER_STATE,) or st.dtype != np.float64:
            shape = getattr(st, "shape", None)
            raise ValueError(
                f"ConingRealiser: its state must be a float64 array of shape ({_REALISER_STATE},), not {shape!r}"
            )
        return st

    @property
    def active(self) -> bool:
        """Whether the cone is being swept (a relaxed mean); off for a plain tilt."""
        return bool(self._st[_ACTIVE])

    @property
    def phi(self) -> float:
        return float(self._st[_PHI])

    @property
    def tilt(self) -> float:
        return float(self._st[_TILT])

    def reset(self) -> None:
        self._st[_ACTIVE] = 0.0
        self._st[_HAS_LAST] = 0.0
        self._st[_TIGHT_N] = 0.0

    def predict_swing(
        self,
        plan: BurnPlan,
        t0_s: float,
        dt_s: float,
        tn: np.ndarray,
        axis_n: np.ndarray,
        lead_s: float,
        follower: AxisFollower | None = None,
        authority: TurnAuthority | None = None,
        gimbal_loss: bool = False,
    ) -> np.ndarray:
        """The velocity (len(tn) - 1, 3) the realised thrust adds to ``plan``'s means over each interval of ``tn``:
        this law run forward from its present state, tick by tick, with the attitude loop following. A cone swings
        the horizontal velocity by up to ``2 A sin(tilt) / rate`` about the mean's, and its tilt lags the plan's
        while it slews; a plan of means is blind to both.

        With a ``follower`` (the body axis and rate now) and ``authority`` (its angular-acceleration bound over
        time, :meth:`GuidanceModel.turn_authority_law`), the thrust axis reaches the commanded direction through the
        attitude loop's slew instead of at once, until it has settled on it: a burn lit while the vehicle rocks or
        points down first thrusts along where it points. Neither the realiser nor the follower is changed.

        ``gimbal_loss`` (with a follower and the motor's ``authority``): the follower runs to the end of ``tn``
        rather than until it settles, and the thrust leans off the axis by the deflection that drives the follower's
        angular acceleration (``sin δ = |α| I / (T l)``, at most the gimbal's limit): a turn, a return to upright
        above all, costs ``T (1 - cos δ)`` of the axial thrust and leans the rest against the turn. The steps' axial
        shares ``cos δ`` (1 where nothing deflects the thrust) are kept as ``last_shares = (t0_s, shares)``, the
        step from ``t0_s`` first: what the thrust estimator's ``axial_net`` read divides out."""
        nout = len(tn) - 1
        steps = max(0, math.ceil((tn[-1] - 1e-9 - t0_s) / dt_s))
        if steps == 0:
            return np.zeros((nout, 3))
        st = self._checked_state().copy()
        st[_LAG] = 0.0
        t = t0_s + dt_s * np.arange(steps)
        ka = np.clip(np.searchsorted(plan.t_s, t + 0.5 * dt_s + lead_s, side="right") - 1, 0, len(plan.a_n) - 1)
        kout = np.clip(np.searchsorted(tn, t + 0.5 * dt_s, side="right") - 1, 0, nout - 1)
        a_n = np.ascontiguousarray(plan.commands[ka], dtype=float)  # the realiser runs on the commands
        a_max = np.ascontiguousarray(plan.a_max[ka], dtype=float)
        if follower is not None and authority is not None:
            fol, kp, kd = follower.state.copy(), follower.kp, follower.kd
            args = authority.kernel_args()
        else:
            fol, kp, kd = np.full(10, -1.0), 0.0, 0.0
            args = TurnAuthority().kernel_args()
        ax_n = np.asarray(axis_n, dtype=float)
        shares = np.ones(steps)
        self.last_shares = (float(t0_s), shares)
        return _predict_swing(
            st,
            self.rate,
            self.tight_tol,
            self.lead_s,
            self.tilt_rate,
            self.down_rate,
            self.hold,
            a_n,
            a_max,
            t,
            kout.astype(np.int64),
            float(tn[0]),
            float(dt_s),
            float(ax_n[0]),
            float(ax_n[1]),
            float(ax_n[2]),
            fol,
            float(kp),
            float(kd),
            *args,
            bool(gimbal_loss),
            nout,
            shares,
        )

    def direction(
        self, a: np.ndarray, a_max: float, dt_s: float, current_axis: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """``(u, u_dot, tilt, rho)``: the thrust direction (n) for the coming tick, its rate, tilt and ρ."""
        ux, uy, uz, dx, dy, tilt, rho = _realiser_step(
            self._checked_state(),
            float(a[0]),
            float(a[1]),
            float(a[2]),
            float(a_max),
            float(dt_s),
            *(float(c) for c in current_axis),
            self.rate,
            self.tight_tol,
            self.lead_s,
            self.tilt_rate,
            self.down_rate,
            self.hold,
        )
        return np.array([ux, uy, uz]), np.array([dx, dy, 0.0]), tilt, rho


@dataclass
class LandingWindow:
    """What the landing optimiser can absorb from one fire instant (:func:`landing_window`)."""

    fire_heights_m: np.ndarray  # (F,) CG height at ignition of each fire candidate (the fall from apogee, upright)
    fire_speeds_m_s: np.ndarray  # (F,) descent speed there
    scales: np.ndarray  # (S,) landing impulse scales
    touchdown_m_s: np.ndarray  # (F, S) planned touchdown speed (the fall after burnout onto the feet)
    ground_violation_m: np.ndarray  # (F, S) deepest dip of the CG below the floor before burnout (0: none)
    best: int  # index of the fire height the nominal motor plans best from


def landing_window(
    model: GuidanceModel,
    cfg: TrajectoryConfig | None = None,
    apogee_m: float = 33.0,
    scales=(0.94, 0.96, 0.98, 1.0, 1.02, 1.04, 1.06),
    offsets: int = 4,
    step: int = 2,
) -> LandingWindow:
    """Plan the landing burn from an upright, windless fall from ``apogee_m`` for motors of impulse ``scales``.

    The nominal motor's best ignition on the fall is found first (every tick from 40 m down to 8 m); then every
    scale is planned from it and from ``offsets`` candidates ``step`` ticks apart on either side. The plan is the
    model's own best case (no tumble, no swing, no wind): a landing the flights cannot make from here is one the
    realisation loses."""
    opt = LandingOptimizer(model, cfg)
    p = np.array([0.0, 0.0, float(apogee_m)])
    v = np.array([0.0, 0.0, -0.05])
    states = []
    while p[2] > 5.0 and len(states) < 2000:
        p, v = coast(model, p, v, _UP3, model.tick_s)
        states.append((p.copy(), v.copy()))
    cand = [i for i, (pp, _v) in enumerate(states) if 8.0 <= pp[2] <= 40.0]
    if not cand:
        raise ValueError(f"landing_window: a fall from {apogee_m} m never passes 8-40 m")
    costs = [opt.solve(0.0, 0.0, states[i][0], states[i][1], _UP3).cost for i in cand]
    i0 = cand[int(np.argmin(costs))]
    idx = [i for i in range(i0 - offsets * step, i0 + offsets * step + 1, step) if 0 <= i < len(states)]
    sc = np.asarray(scales, dtype=float)
    td = np.zeros((len(idx), len(sc)))
    gv = np.zeros_like(td)
    for a, i in enumerate(idx):
        for b, s in enumerate(sc):
            plan = opt.solve(0.0, 0.0, states[i][0], states[i][1], _UP3, scale=float(s))
            td[a, b], gv[a, b] = plan.touchdown_speed_m_s, plan.ground_violation_m
    return LandingWindow(
        np.array([states[i][0][2] for i in idx]),
        np.array([-states[i][1][2] for i in idx]),
        sc,
        td,
        gv,
        idx.index(i0),
    )
