"""The mission core: phases, ascent guidance, the fire decision and the landing burn, one call per tick.

:class:`Guidance` is what the guidance node and the in-process runner call: ``step(t, nav, imu) -> GuidanceOutput``
with the tick's navigation estimate and accelerometer samples. It owns

* the phase machine (:mod:`.phases`),
* the ascent guidance (§5.2, last paragraph): a horizontal position loop over the target (the pad) whose
  acceleration command sets the thrust direction, tilt-limited, desired rate 0,
* the landing scheme: ``trajectory`` (§5.2 convexified, :mod:`.trajectory`: the fire instant and the thrust
  direction both from the optimisation, re-planned during the burn) or ``ignition`` (§5.1, :mod:`.ignition`: the
  fire instant from the γ table, a vertical burn),
* the thrust estimator: the delivered thrust from the accelerometer (the motor's real impulse is only known once it
  burns), which re-scales the planner's thrust curve, and the ignition instant detected from the thrust onset.

The setpoint is an attitude (``q_nd``, ``omega_d``): the direction of the thrust to fly. The roll about the thrust
axis is left where it is (the shortest rotation from the current attitude).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np

from vtvl_common.detections import DetectionLog
from vtvl_common.quaternion import mul, rotate, rotate_inv, shortest_arc

from .config import GuidanceConfig
from .model import G, GuidanceModel, TurnAuthority
from .phases import PhaseMachine
from .trajectory import AxisFollower, BurnPlan, ConingRealiser, LandingOptimizer, coast, coast_tumble

__all__ = ["NavEstimate", "GuidanceOutput", "ThrustEstimator", "Guidance", "FAULT_FLAGS", "detection_log"]

#: the status values that say guidance met a fault (present on the ticks it did): the landing motor fired and not
#: lit after ``phases.ignition_timeout_s``, lit after it after all, a tick run without IMU samples that were lost
FAULT_FLAGS = ("landing_motor_failed", "landing_motor_late", "imu_samples_missing")


def detection_log() -> DetectionLog:
    """Guidance's detections (/gnc/events): the ABORT phase and each fault flag (:data:`FAULT_FLAGS`)."""
    return DetectionLog("guidance", {"ABORT": 2}, flags=FAULT_FLAGS)


_UP = np.array([0.0, 0.0, 1.0])
_COST_TRACE = 1e-4  # the share of the raw cost kept past the saturation of the fire decision's outcomes
#: three-point Gauss-Hermite rule for E[f(s)], s ~ N(1, sigma^2): nodes 1 + k sigma, weights
_GH = ((-math.sqrt(3.0), 1.0 / 6.0), (0.0, 2.0 / 3.0), (math.sqrt(3.0), 1.0 / 6.0))
#: three-point Gauss-Legendre rule for E[f(d)], d uniform on [-δ, δ]: nodes k δ, weights
_GL = ((-math.sqrt(0.6), 5.0 / 18.0), (0.0, 4.0 / 9.0), (math.sqrt(0.6), 5.0 / 18.0))


def _saturated(cost: float, c) -> float:
    """A plan's cost as one outcome of the fire decision's expectation: ``cap (1 - exp(-J/cap))`` plus a trace of
    ``J`` (strictly increasing, so outcomes deep past the cap still order). A weak motor's crash at 10 m/s is no worse
    a failure than one at 3 m/s; counted in full, its ground penalty outweighed the likely motors and lit the burn
    early, leaving a surplus the coning could not shed."""
    cap = c.expected_cost_cap
    if not math.isfinite(cost):
        return cap + _COST_TRACE * 1e9
    return cap * (1.0 - math.exp(-cost / cap)) + _COST_TRACE * cost


@dataclass
class NavEstimate:
    """What guidance knows at tick k from ``/nav/odom`` (frames of DESIGN.md §4)."""

    t_s: float
    p_n: np.ndarray
    v_n: np.ndarray
    q_nb: np.ndarray
    omega_b: np.ndarray
    degraded: bool = False

    def valid(self) -> bool:
        return bool(
            not self.degraded
            and np.all(np.isfinite(self.p_n))
            and np.all(np.isfinite(self.v_n))
            and np.all(np.isfinite(self.q_nb))
            and abs(float(np.linalg.norm(self.q_nb)) - 1.0) < 1e-3
        )


@dataclass
class GuidanceOutput:
    """One tick of guidance: the setpoint, the fire command and what led to them."""

    t_s: float
    phase: str
    q_nd: np.ndarray
    omega_d_b: np.ndarray
    landing_ignition_s: float | None
    fire: bool
    fire_offset_s: float = 0.0
    info: dict[str, float | str] = field(default_factory=dict)


THRUST_READS = ("axial", "magnitude", "axial_net")


class ThrustEstimator:
    """A motor's delivered thrust from the accelerometer (module docstring): the landing motor's, or with
    ``motor="ascent"`` the ascent motor's (the landing motor full; the onset then has to exceed the vehicle's weight,
    which the pad's reaction reads as until liftoff).

    ``T_meas = m f_z - F_aero,z`` along the body axis (``f`` the specific force, the model's aero force removed);
    the ignition instant is the first sample above ``onset_n`` minus the time the nominal curve takes to reach it,
    and the scale is the ratio of the measured to the nominal impulse since then (once 2 N s have accrued).

    The reads (``read``): ``axial`` counts the thrust along the body axis, so whatever the gimbal turned off the axis
    reads as a weaker motor; ``magnitude`` reads ``|m f - F_aero|``, the motor itself; ``axial_net`` is the axial read
    with the turns the plans predict divided out: each tick's nominal impulse is weighted by the axial share
    ``cos δ`` the last plan's follower predicted for that tick (``share`` in :meth:`update`), so the scale is the
    motor times what the loop lost beyond the predicted turns (plans that model those turns then count them once).
    """

    def __init__(self, model: GuidanceModel, onset_n: float = 3.0, motor: str = "landing", read: str = "axial"):
        if motor not in ("landing", "ascent"):
            raise ValueError(f"ThrustEstimator: motor must be 'landing' or 'ascent', not {motor!r}")
        if read not in THRUST_READS:
            raise ValueError(f"ThrustEstimator: read must be one of {THRUST_READS}, not {read!r}")
        self.read = read
        self.model = model
        self.onset_n = onset_n
        self._ascent = motor == "ascent"
        self.motor = model.ascent if self._ascent else model.landing
        self.burn_s = float(self.motor.burn_time_s) if self.motor is not None else 0.0
        self.t_onset_nominal = self._onset_time(1.0)
        self.t_fire: float | None = None
        self.t_ignition: float | None = None
        self.detected = False
        self.scale = 1.0
        self.scale_magnitude = 1.0  # the magnitude read, kept whatever ``read`` is (when the attitude is given)
        self._i_mag = 0.0
        self._i_meas = 0.0
        self._i_nom = 0.0
        self._i_nom_share = 0.0  # the nominal impulse times the predicted axial share (the axial_net read)
        self._t_last: float | None = None
        self._prev: tuple[float, float] | None = None
        self._t_cross = 0.0

    def _onset_time(self, scale: float) -> float:
        """Time after ignition at which a motor of impulse ``scale`` first reaches ``onset_n``."""
        m = self.motor
        if m is None:
            return 0.0
        tn, fn = np.asarray(m.time_s, float), scale * np.asarray(m.thrust_n, float)
        above = np.flatnonzero(fn >= self.onset_n)
        if len(above) == 0:
            return 0.0
        i = int(above[0])
        if i == 0:
            return float(tn[0])
        t0, t1, f0, f1 = tn[i - 1], tn[i], fn[i - 1], fn[i]
        return float(t0 + (self.onset_n - f0) * (t1 - t0) / (f1 - f0))

    @property
    def ready(self) -> bool:
        """Whether the scale has been estimated (the onset seen and 2 N s of nominal impulse since)."""
        return self.detected and self._i_nom > 2.0

    def fired(self, t_fire_s: float) -> None:
        self.t_fire = t_fire_s
        self.t_ignition = t_fire_s + (0.0 if self._ascent else self.model.ignition_delay_s)

    def _mass_cg(self, tau_s: float) -> tuple[float, float]:
        m_ = self.model
        if self._ascent:
            return m_.ascent_mass_cg(tau_s)
        return m_.mass_cg(float(m_.landing_impulse(max(tau_s, 0.0))))

    def _nominal_thrust(self, tau_s: float) -> float:
        if self._ascent:
            return float(self.motor.thrust(tau_s))
        return float(self.model.landing_thrust(tau_s))

    def update(
        self,
        samples: list[tuple[float, np.ndarray]],
        v_n: np.ndarray,
        axis_n: np.ndarray,
        z_m: float,
        feet_height_m: float = math.inf,
        q_nb: np.ndarray | None = None,
        share: float = 1.0,
    ) -> None:
        """Feed the tick's accelerometer samples ``(t_s, f_b)``. Within 0.1 m of the ground the estimate is frozen
        (the legs' reaction would read as thrust). The magnitude read needs the attitude ``q_nb`` (the specific force
        is rotated to n, where the model's aero force is); ``share`` is the axial share the plans predicted for these
        samples (the ``axial_net`` read; the other reads ignore it)."""
        if not 0.0 < share <= 1.0:
            raise ValueError(f"ThrustEstimator: the predicted axial share must be in (0, 1], not {share!r}")
        if self.read == "magnitude" and q_nb is None and samples:
            raise ValueError("ThrustEstimator: the magnitude read needs the attitude q_nb")
        if self.t_fire is None or feet_height_m < 0.1:
            return
        m_ = self.model
        for t, f in samples:
            if t < self.t_fire:
                continue
            tau = t - (self.t_ignition or t)
            m, cg = self._mass_cg(tau)
            fa = m_.aero_force_n(v_n, axis_n, z_m, cg)
            t_mag = math.nan
            if q_nb is not None:
                t_mag = float(np.linalg.norm(m * rotate(q_nb, np.asarray(f, dtype=float)) - fa))
            if self.read == "magnitude":
                t_meas = t_mag
            else:
                t_meas = m * float(f[2]) - float(np.dot(fa, axis_n))
            if not self.detected:
                if t_meas > self.onset_n:
                    self.detected = True
                    t_cross = t
                    if self._prev is not None and t_meas > self._prev[1]:  # interpolate the crossing
                        t0, f0 = self._prev
                        t_cross = t0 + (self.onset_n - f0) * (t - t0) / (t_meas - f0)
                    self._t_cross = t_cross
                    self.t_ignition = t_cross - self.t_onset_nominal
                    self._t_last = t
                else:
                    self._prev = (t, t_meas)
                continue
            dt = t - self._t_last if self._t_last is not None else 0.0
            self._t_last = t
            tau = t - self.t_ignition
            if tau > self.burn_s - 0.15:  # the tail-off: thrust small, the aero dominates the error
                continue
            self._i_meas += t_meas * dt
            self._i_mag += t_mag * dt
            f_nom = self._nominal_thrust(tau) * dt
            self._i_nom += f_nom
            self._i_nom_share += f_nom * share
            if self._i_nom > 2.0:
                den = self._i_nom_share if self.read == "axial_net" else self._i_nom
                self.scale = float(np.clip(self._i_meas / den, 0.7, 1.3))
                if math.isfinite(self._i_mag):
                    self.scale_magnitude = float(np.clip(self._i_mag / self._i_nom, 0.7, 1.3))
                # a weaker motor reaches the onset threshold later after its ignition
                self.t_ignition = self._t_cross - self._onset_time(self.scale)


class Guidance:
    """The mission core (module docstring)."""

    def __init__(self, model: GuidanceModel, cfg: GuidanceConfig | None = None):
        self.model = model
        self.cfg = cfg or GuidanceConfig()
        self.phases = PhaseMachine(self.cfg.phases)
        self.tick_s = model.tick_s
        self.opt = LandingOptimizer(model, self.cfg.trajectory.to_trajectory_config())
        self.realiser = ConingRealiser(
            self.cfg.trajectory.cone_rate_rad_s,
            lead_s=self.cfg.trajectory.lead_s,
            return_rate_rad_s=self.cfg.trajectory.return_rate_rad_s,
            hold_ticks=self.cfg.trajectory.cone_hold_ticks,
        )
        tc = self.cfg.trajectory
        self._gimbal_loss = bool(tc.gimbal_loss and tc.slew_model)
        self.thrust = ThrustEstimator(model, read=tc.thrust_read)
        self.energy = None
        if self.cfg.ascent.energy_management and model.ascent is not None:
            from .energy import AscentEnergy

            self.energy = AscentEnergy(model, self.cfg.ascent)
            self._ascent_realiser = ConingRealiser(
                self.cfg.trajectory.cone_rate_rad_s, lead_s=self.cfg.trajectory.lead_s
            )
        self.fired = False
        self.t_fire: float | None = None
        self.plan: BurnPlan | None = None
        self.failed_solves = 0
        self.disturbance_n = np.zeros(3)  # vertical acceleration the plans miss (measured during the burn)
        self._k = 0
        self._righted = False  # the axis has come onto the commanded direction since the landing ignition
        self._share_next = 1.0  # the axial share the last replan predicted for the coming tick (axial_net read)
        self.plan_log: list[dict[str, float]] = []
        self.rescues = 0  # replans that took the rescue tilt (trajectory.rescue_tilt_rad)
        self.fire_log: list[dict[str, float]] = []
        self._ignition_table = None
        if self.cfg.scheme == "ignition":
            from .ignition import IgnitionTable

            self._ignition_table = IgnitionTable.cached(model, self.cfg.ignition)

    def warm_up(self) -> None:
        """Run every kernel once (numba compiles on first call, the first conic solve sets up its workspace), so
        the first ticks of a flight are not slow; leaves the mission state untouched."""
        q = np.array([1.0, 0.0, 0.0, 0.0])
        self._attitude_for(q, np.array([0.1, 0.0, 1.0]), np.array([0.0, 0.1, 0.0]))
        t_ig = 1.0
        plan = self.opt.solve(t_ig, t_ig, np.array([0.0, 0.0, 30.0]), np.array([0.0, 0.0, -17.0]), _UP)
        self.opt.solve_times_s.clear()
        # the swing prediction's compiled loop, with and without the slew model, and the realiser's own step
        realiser = copy.copy(self.realiser)
        realiser._st = realiser._st.copy()
        fol = AxisFollower(np.array([0.3, 0.0, 0.95]), np.array([0.0, 1.0, 0.0]))
        if plan.ok:
            realiser.predict_swing(plan, t_ig, self.tick_s, plan.t_s, _UP, 0.0)
            realiser.predict_swing(
                plan, t_ig, self.tick_s, plan.t_s, _UP, 0.0, fol, self.model.turn_authority_law(t_ig)
            )
        realiser.direction(np.array([1.0, 0.0, 10.0]), 12.0, self.tick_s, _UP)
        self.thrust.update([], np.zeros(3), _UP, 0.0)

    # -- helpers -----------------------------------------------------------------------------------------
    @staticmethod
    def _attitude_for(q_nb: np.ndarray, u_n: np.ndarray, u_dot_n: np.ndarray | None = None):
        """``(q_nd, omega_d_b)``: the attitude with body z along ``u_n`` nearest the current one, and the body
        rate that turns the axis at ``u_dot_n``."""
        axis = rotate(q_nb, _UP)
        q_nd = mul(shortest_arc(axis, u_n / np.linalg.norm(u_n)), q_nb)
        w_n = np.cross(u_n, u_dot_n) if u_dot_n is not None else np.zeros(3)
        return q_nd, rotate_inv(q_nd, w_n)

    def _ascent_direction(self, nav: NavEstimate) -> np.ndarray:
        c = self.cfg.ascent
        err = np.array([c.target_x_m, c.target_y_m]) - nav.p_n[:2]
        a = c.position_gain_1_s2 * err - c.velocity_gain_1_s * nav.v_n[:2]
        d = np.array([a[0], a[1], G])
        d /= np.linalg.norm(d)
        tilt = math.acos(float(np.clip(d[2], -1.0, 1.0)))
        if tilt > c.max_tilt_rad:
            h = math.hypot(d[0], d[1])
            s = math.sin(c.max_tilt_rad)
            d = np.array([s * d[0] / h, s * d[1] / h, math.cos(c.max_tilt_rad)])
        return d

    def _cost(
        self,
        t_now: float,
        t_fire: float,
        nav: NavEstimate,
        axis: np.ndarray,
        scale: float,
        delay_error_s: float = 0.0,
        slew: bool = False,
    ) -> float:
        """Cost of a landing burn fired at ``t_fire`` with a motor of impulse ``scale`` whose ignition comes
        ``delay_error_s`` later than nominal (coast, then one solve); with ``slew``, the axis turns from its
        present attitude and rate (:class:`AxisFollower`) instead of pointing where the plan wants at once."""
        t_ig = t_fire + self.model.ignition_delay_s + delay_error_s
        swing = None
        if slew:
            # the axis tumbles on under the aerodynamic moment until the motor lights, then the loop rights it
            c = self.cfg.trajectory
            w_n = rotate(nav.q_nb, nav.omega_b)
            p, v, axis, w_n = coast_tumble(self.model, nav.p_n, nav.v_n, axis, w_n, t_ig - t_now)
            fol = AxisFollower(axis, w_n, c.slew_natural_frequency_rad_s, c.slew_damping)
            swing = self._upright_swing(t_ig, fol, scale, t_ig)
        else:
            p, v = coast(self.model, nav.p_n, nav.v_n, axis, t_ig - t_now)
        plan = self.opt.solve(t_ig, t_ig, p, v, axis, scale=scale, pad_xy=self._pad(), swing=swing)
        return plan.cost

    def _solve_rescued(self, solve) -> tuple[BurnPlan, bool]:
        """``(plan, rescued)``: ``solve(None)`` (the tilt bound ``max_tilt_rad``), and if that plan predicts a failed
        landing (planned touchdown above ``rescue_speed_m_s``) with ``rescue_tilt_rad`` above ``max_tilt_rad``, also
        ``solve(rescue_tilt_rad)``, flown if it lands softer."""
        tc = self.cfg.trajectory
        new = solve(None)
        if tc.rescue_tilt_rad > tc.max_tilt_rad and new.ok and new.touchdown_speed_m_s > tc.rescue_speed_m_s:
            alt = solve(tc.rescue_tilt_rad)  # a larger tilt may still shed what the bound cannot
            if alt.ok and alt.touchdown_speed_m_s < new.touchdown_speed_m_s:
                self.rescues += 1
                return alt, True
        return new, False

    def _upright_gain(self) -> float:
        """The upright end's motor over the rest of the burn's, as the plans take it (``trajectory.upright_read``)."""
        th = self.thrust
        if self.cfg.trajectory.upright_read != "magnitude" or not th.ready or th.read == "magnitude":
            return 1.0
        return float(np.clip(th.scale_magnitude / th.scale, 0.9, 1.1))

    def _burn_slew(self, nav: NavEstimate, axis: np.ndarray, t_ig: float) -> tuple[AxisFollower, TurnAuthority]:
        """The replans' slew model from the estimate, and its authority: the righting's loop after ignition, or once
        the axis has been righted the cone's and its returns' (``trajectory.return_*``)."""
        c = self.cfg.trajectory
        if self._righted:
            wn, zeta, factor = c.return_natural_frequency_rad_s, c.return_damping, c.return_authority_factor
        else:
            wn, zeta, factor = c.slew_natural_frequency_rad_s, c.slew_damping, c.slew_authority_factor
        fol = AxisFollower(axis, rotate(nav.q_nb, nav.omega_b), wn, zeta)
        return fol, self.model.turn_authority_law(t_ig, self.thrust.scale, factor)

    def _upright_swing(self, t0: float, fol: AxisFollower, scale: float, t_ig: float):
        """The swing of a burn whose plan is not known yet: the loop turning the axis upright from ``fol``."""
        auth = self.model.turn_authority_law(t_ig, scale, self.cfg.trajectory.slew_authority_factor)

        def swing(tn, A, t0=t0, fol=fol, auth=auth):
            n = len(tn) - 1
            states = np.full((n + 1, 3), np.nan)  # only the means matter to the prediction: straight up, full thrust
            up = BurnPlan(
                tn, states, states, np.column_stack([np.zeros(n), np.zeros(n), A]), A, 0.0, 0.0, "optimal", 0.0
            )
            return self.realiser.predict_swing(
                up,
                t0,
                self.tick_s,
                tn,
                np.array(fol.r),
                0.0,
                fol,
                auth,
                self._gimbal_loss,
            )

        return swing

    def _expected_cost(self, t_now: float, t_fire: float, nav: NavEstimate, axis: np.ndarray) -> float:
        """Expected cost over the motor's impulse (normal, σ: 3-point Gauss-Hermite) and its ignition delay
        (uniform ±δ: 3-point Gauss-Legendre), neither known before the motor burns (the impulse centred on
        ``fire_motor_scale`` times the nominal); each outcome's cost saturates at ``expected_cost_cap``
        (:func:`_saturated`)."""
        c = self.cfg.trajectory
        sig, dl = c.motor_scatter_sigma, c.ignition_delay_scatter_s
        scales = _GH if sig > 0.0 else ((0.0, 1.0),)
        delays = _GL if dl > 0.0 else ((0.0, 1.0),)
        return sum(
            ws
            * wd
            * _saturated(
                self._cost(t_now, t_fire, nav, axis, c.fire_motor_scale * (1.0 + ks * sig), kd * dl, slew=c.slew_fire),
                c,
            )
            for ks, ws in scales
            for kd, wd in delays
        )

    def _update_disturbance(self, t: float, q_nb: np.ndarray, imu, feet_height_m: float) -> None:
        """Integrate the gap between the vertical acceleration measured over the last tick (accelerometer, rotated
        by the estimate, plus gravity) and the one the current plan predicted for it: what the plans miss (the
        thrust off the body axis while the gimbal works, the attitude loop's lag, aero model error). Frozen near
        the ground (the legs)."""
        c = self.cfg.trajectory
        if self.plan is None or not self.plan.ok or not imu or feet_height_m < 0.1 or c.disturbance_time_s <= 0.0:
            return
        f_n = np.mean([rotate(q_nb, np.asarray(f, dtype=float)) for _t, f in imu], axis=0)
        acc = f_n + np.array([0.0, 0.0, -G])
        pl = self.plan
        tm = t - 0.5 * self.tick_s
        k = int(np.clip(np.searchsorted(pl.t_s, tm, side="right") - 1, 0, len(pl.a_n) - 1))
        acc_pred = (pl.v_n[k + 1] - pl.v_n[k]) / (pl.t_s[k + 1] - pl.t_s[k])
        gain = min(1.0, self.tick_s / c.disturbance_time_s)
        self.disturbance_n[2] += gain * float(acc[2] - acc_pred[2])
        self.disturbance_n[2] = float(np.clip(self.disturbance_n[2], -1.0, 1.0))

    def _pad(self) -> tuple[float, float]:
        return (self.cfg.ascent.target_x_m, self.cfg.ascent.target_y_m)

    def _decide_fire(self, nav: NavEstimate, axis: np.ndarray) -> tuple[bool, float, dict]:
        """``(fire, offset_s, info)`` for the coming tick (module docstring; :mod:`.trajectory`)."""
        t = nav.t_s
        tick = self.tick_s
        c = self.cfg.trajectory
        if self._ignition_table is not None:
            m_ = self.model
            h = float(nav.p_n[2]) - m_.standing_cg_height(m_.mass_cg(m_.landing.total_impulse_ns)[1])
            gamma = self._ignition_table.gamma(h, float(-nav.v_n[2]))
            info = {"gamma_s": gamma}
            wait = gamma - self.model.ignition_delay_s
            if wait < tick:
                return True, max(0.0, wait), info
            return False, 0.0, info
        j_now = self._cost(t, t, nav, axis, 1.0)
        j_next = self._cost(t, t + tick, nav, axis, 1.0)
        info = {"cost_now": j_now, "cost_next": j_next}
        # far from the window (the nominal motor would stop well above the ground either way) the nominal cost
        # alone says wait; near it, every comparison is of the expected cost over the motor's scatter (a weak
        # motor fired at the nominal optimum lands short: the robust instant is earlier), and of the burn lit at the
        # attitude the tumble will have then (the window is found without it: near apogee every later instant
        # looks worse to a vehicle turning away from upright, and would fire at once)
        if j_next < j_now and j_next > c.expected_cost_window:
            return False, 0.0, info
        if c.slew_fire:
            # the tilt the burn would light in: a flip from far off upright costs a loss the slew model only roughly
            # knows, so wait for the rocking to bring the axis up, until waiting makes even an upright burn worse
            w_n = rotate(nav.q_nb, nav.omega_b)
            _p, _v, ax_ig, _w = coast_tumble(self.model, nav.p_n, nav.v_n, axis, w_n, self.model.ignition_delay_s)
            tilt_ig = math.acos(float(np.clip(ax_ig[2], -1.0, 1.0)))
            info["tilt_at_ignition_rad"] = tilt_ig
            if tilt_ig > c.max_fire_tilt_rad and j_next < j_now:
                return False, 0.0, info
        offsets = [tick * j / c.fire_candidates for j in range(c.fire_candidates)]
        now = [self._expected_cost(t, t + o, nav, axis) for o in offsets]
        later = [self._expected_cost(t, t + k * tick, nav, axis) for k in range(1, c.lookahead_ticks + 1)]
        j_best = int(np.argmin(now))
        info.update({"expected_now": now[j_best], "expected_later": min(later)})
        if now[j_best] > min(later):
            return False, 0.0, info
        if min(later) <= now[j_best] + c.expected_cost_tie and j_next < j_now:
            # a tie on the expected cost (it is flat near its minimum, saturated): the nominal motor decides
            info["tie"] = 1.0
            return False, 0.0, info
        return True, offsets[j_best], info

    # -- one tick ----------------------------------------------------------------------------------------
    def step(self, nav: NavEstimate, imu: list[tuple[float, np.ndarray]]) -> GuidanceOutput:
        """Tick ``nav.t_s``: ``imu`` holds the tick's ``(t_s, specific force f_b m/s²)`` samples."""
        self._k += 1
        t = nav.t_s
        valid = nav.valid()
        q = np.asarray(nav.q_nb, dtype=float) if valid else np.array([1.0, 0.0, 0.0, 0.0])
        axis = rotate(q, _UP)
        _m, cg = self.model.mass_cg(0.0)
        tilt = math.acos(float(np.clip(axis[2], -1.0, 1.0)))
        feet = self.model.feet_height(float(nav.p_n[2]), tilt, cg) if valid else math.inf
        if self.fired:
            self.thrust.update(imu, nav.v_n, axis, float(nav.p_n[2]), feet, q, self._share_next)
            t_ig = self.thrust.t_ignition
            self.phases.t_burnout_s = (t_ig if t_ig is not None else math.inf) + self.model.landing_burn_s
        self._share_next = 1.0
        info: dict[str, float | str] = {"feet_height_m": feet}
        th = self.thrust
        if self.fired and not th.detected and th.t_fire is not None and self.phases.phase == "LANDING_BURN":
            # no thrust onset long after the nominal one: the landing motor did not light, no landing is possible
            late = t - (th.t_fire + self.model.ignition_delay_s + th.t_onset_nominal)
            if late > self.cfg.phases.ignition_timeout_s:
                info["landing_motor_failed"] = 1.0
                self.phases.abort(t)
        elif self.fired and th.detected and self.phases.resume_burn(t):
            info["landing_motor_late"] = 1.0  # it lit after the timeout: the burn goes on (replanned on what it gives)
        phase = self.phases.step(t, [f for _t, f in imu], np.asarray(nav.v_n, float), valid, feet)
        fire, offset = False, 0.0
        u, u_dot = _UP.copy(), None
        k = 1.0
        if self.energy is not None and phase in ("PAD", "ASCENT") and valid:
            # the estimator sees the ascent motor from its onset, which the liftoff detection may follow
            k, einfo = self.energy.step(t, float(nav.p_n[2]), float(nav.v_n[2]), imu, nav.v_n, axis)
            info.update(einfo)
        if phase == "ASCENT" and valid:
            u = self._ascent_direction(nav)
            if self.energy is not None:
                tau = t - (self.energy.estimator.t_ignition or t)
                m_a, _cg = self.model.ascent_mass_cg(tau)
                a_max = self.energy.estimator.scale * float(self.model.ascent.thrust(tau)) / m_a
                if a_max > 0.0 and (k < 1.0 or self._ascent_realiser.active):
                    # the mean thrust k A u, flown by coning: 1 - k of the vertical thrust given up, no side force
                    u, u_dot, _tl, _rho = self._ascent_realiser.direction(k * a_max * u, a_max, self.tick_s, axis)
        elif phase == "DESCENT" and valid and not self.fired:
            fire, offset, finfo = self._decide_fire(nav, axis)
            info.update(finfo)
        elif phase == "ABORT" and not self.fired and self._ignition_table is not None and valid:
            fire, offset, finfo = self._decide_fire(nav, axis)
        if fire:
            self.fired = True
            self.t_fire = t + offset
            self.thrust.fired(self.t_fire)
            self.phases.fired = True
            self.fire_log.append(
                {
                    "t_fire_s": self.t_fire,
                    "z_m": float(nav.p_n[2]),
                    "vz_m_s": float(nav.v_n[2]),
                    "tilt_rad": tilt,  # the estimate's, at the decision (the coast tumbles)
                    "rate_rad_s": float(np.linalg.norm(np.asarray(nav.omega_b, dtype=float)[:2])),
                }
            )
        t_ig = self.thrust.t_ignition
        burning = self.fired and t_ig is not None and t < t_ig + self.model.landing_burn_s
        if burning and valid and self.cfg.scheme == "trajectory":
            self._update_disturbance(t, q, imu, feet)
            if self.plan is None or self._k % self.cfg.trajectory.replan_ticks == 0:
                t_replan = time.perf_counter()
                swing = None
                tc = self.cfg.trajectory
                # the slew model covers the righting after ignition; once the axis has come onto the command, the
                # loop tracks the cone as the swing prediction already assumes
                # (with the gimbal's loss the follower runs through the burn: the returns to upright are in it)
                fol = auth = None
                if tc.slew_model and (self._gimbal_loss or not self._righted):
                    fol, auth = self._burn_slew(nav, axis, t_ig)

                # with the loop's lag in the plans, their commands are flown as they come (no lead)
                lag = tc.lag_s > 0.0 and fol is None
                if tc.cone_feedforward and self.plan is not None and self.plan.ok:
                    prev, lead = self.plan, 0.0 if self.plan.c_n is not None else tc.plan_lead_s

                    def swing(tn, _A, prev=prev, lead=lead, t=t, axis=axis, fol=fol, auth=auth):
                        return self.realiser.predict_swing(
                            prev, t, self.tick_s, tn, axis, lead, fol, auth, self._gimbal_loss
                        )

                elif fol is not None:
                    swing = self._upright_swing(t, fol, self.thrust.scale, t_ig)

                p0, v0 = nav.p_n, nav.v_n
                if t < t_ig:  # lit but not burning yet: the plan starts from the state the motor will light in
                    p0, v0 = coast(self.model, p0, v0, axis, t_ig - t)
                kw = dict(
                    scale=self.thrust.scale,
                    pad_xy=self._pad(),
                    warm=self.plan,
                    disturbance_n=self.disturbance_n,
                    swing=swing,
                    lag=lag,
                    margin=tc.thrust_margin,
                    margin_s=tc.thrust_margin_s,
                    upright_gain=self._upright_gain(),
                )
                new, rescued = self._solve_rescued(
                    lambda tilt: self.opt.solve(t, t_ig, p0, v0, axis, max_tilt_rad=tilt, **kw)
                )
                self.plan_log.append(
                    {
                        "t_s": t,
                        "solve_s": new.solve_s,
                        "replan_s": time.perf_counter() - t_replan,
                        "cost": new.cost,
                        "touchdown_speed_m_s": new.touchdown_speed_m_s,
                        "scale": self.thrust.scale,
                        "ok": 1.0 if new.ok else 0.0,
                        "status": new.status,
                        "rescued": 1.0 if rescued else 0.0,
                    }
                )
                t0_sh, shares = self.realiser.last_shares
                if swing is not None and len(shares) and abs(t0_sh - t) < 1e-9:
                    self._share_next = float(shares[0])  # the coming tick's, as the follower predicts it
                if new.ok or self.plan is None:
                    self.plan = new  # a failed solve keeps flying the last good plan
                else:
                    self.failed_solves += 1
            if self.plan.ok:
                # the plan a little ahead: the attitude loop takes ~0.1 s to turn the thrust where it is asked
                lead = 0.0 if self.plan.c_n is not None else self.cfg.trajectory.plan_lead_s
                tq = t + 0.5 * self.tick_s + lead
                a, a_max = self.plan.accel_at(tq)
                u, u_dot, tilt_cmd, rho = self.realiser.direction(a, a_max, self.tick_s, axis)
                if self.cfg.trajectory.rate_feedforward and not self.realiser.active:
                    # a plain tilt: along the plan's path between its intervals, with the path's turn rate fed forward
                    # (stepped from interval to interval with no rate, the loop trails a ramp back to upright by
                    # ~0.25 s, and the vertical thrust it loses there comes too late to make up)
                    u = self.plan.direction_at(tq)
                    u_dot = (self.plan.direction_at(tq + self.tick_s) - u) / self.tick_s
                    tilt_cmd = math.acos(float(np.clip(u[2], -1.0, 1.0)))
                if (
                    t_ig is not None
                    and t > t_ig
                    and float(np.dot(u, axis)) > math.cos(self.cfg.trajectory.righted_tilt_rad)
                ):
                    self._righted = True
                info.update(
                    {
                        "tilt_cmd_rad": tilt_cmd,
                        "cone_rho": rho,
                        "plan_td_m_s": self.plan.touchdown_speed_m_s,
                        "disturbance_z_m_s2": float(self.disturbance_n[2]),
                    }
                )
        q_nd, w_d = self._attitude_for(q, u, u_dot)
        info["thrust_scale"] = self.thrust.scale
        return GuidanceOutput(t, phase, q_nd, w_d, t_ig if self.fired else None, fire, offset, info)
