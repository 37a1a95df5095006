"""The plant: 6-DOF vehicle + motors + actuators + aerodynamics + wind + sensors, one lockstep tick at a time.

``Plant.step(cmd_moment_b, fire_landing)`` advances ``t_k -> t_k+1`` with one numba call
(:func:`.dynamics.integrate_tick`) that integrates every RK4 sub-step of the tick; the sub-steps end
exactly on the tick's breakpoints (IMU/baro/GNSS sample instants, actuator switch instants, motor ignition
and burnout), so the sensors see the true state and specific force of their own instants. Liftoff,
apogee and touchdown are located inside the step. See docs/physics.md.

GNSS fixes are measured at their grid instants and published ``gnss.latency_s`` later: the plant keeps the
measured fixes in a queue and delivers, in each tick's output, those whose publication instant falls in
``(t_k, t_k+1]`` (docs/sensors.md).

ROS-free. Randomness: ``np.random.SeedSequence(seed).spawn(4)`` -> one generator each for IMU, baro, wind
and GNSS, so the models are independent and a run is reproducible from its seed. ``spawn(4)[:3]`` equals
``spawn(3)`` (children are numbered by their spawn key), so the GNSS generator, always spawned whether the
receiver is enabled or not, leaves the IMU, baro and wind streams of a seed as they were.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from vtvl_common.quaternion import tilt_angle
from vtvl_common.samples import BaroSample, ImuSample
from vtvl_common.timing import sample_times
from vtvl_common.vehicle.aero import aero_params
from vtvl_common.vehicle.config import VehicleConfig
from vtvl_common.vehicle.massprops import mass_properties, massprops_params
from vtvl_common.vehicle.motor import EngMotor, load_motors

from . import dynamics as dyn
from .actuators import ActuatorTiming
from .sensors import BaroModel, GnssModel, ImuModel
from .wind import WindModel

__all__ = ["G0", "Event", "ImuSample", "BaroSample", "GnssSample", "Truth", "Actuators", "TickOutput", "Plant"]

#: standard gravity, m/s^2 (DESIGN.md §4)
G0 = 9.80665

_TIME_EPS = 1e-9


@dataclass(frozen=True)
class Event:
    """A discrete event of the flight.

    Attributes
    ----------
    t_s : float
        Instant of the event, s (located inside the physics step where applicable).
    name : str
        One of ``liftoff, ascent_ignition, ascent_burnout, landing_fire_command, landing_ignition,
        landing_burnout, apogee, touchdown, timeout, disturbance_start, disturbance_end``.
    message : str
        Human-readable summary.
    values : dict[str, float]
        Event values (SI units, names carry units).
    """

    t_s: float
    name: str
    message: str
    values: dict[str, float | str] = field(default_factory=dict)


class GnssSample(NamedTuple):
    """One GNSS fix: measurement instant s, publication instant s, position m (n, ENU), velocity m/s (n).

    ``publish_t_s = t_s + gnss.latency_s``; the fix is delivered in the output of the tick whose window
    ``(t_k, t_k+1]`` contains ``publish_t_s``. Position and velocity are those of the centre of mass at
    ``t_s`` plus the receiver noise.
    """

    t_s: float
    publish_t_s: float
    p_n: np.ndarray
    v_n: np.ndarray


@dataclass(frozen=True)
class Truth:
    """True state at ``t_s`` (n = ENU at the pad, b = body at the current CG)."""

    t_s: float
    p_n: np.ndarray  # m, CG position
    v_n: np.ndarray  # m/s
    q_nb: np.ndarray  # Hamilton [w, x, y, z], body -> n
    omega_b: np.ndarray  # rad/s, body rates w.r.t. n, body axes
    a_n: np.ndarray  # m/s^2, CG acceleration, n
    specific_force_b: np.ndarray  # m/s^2, (aero + thrust + ground normal)/m, body
    mass_kg: float
    cg_from_tail_m: float
    inertia_b_kg_m2: np.ndarray  # diagonal (I_xx, I_yy, I_zz) about the CG
    on_pad: bool
    wind_n: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m/s, air velocity held over the tick


@dataclass(frozen=True)
class Actuators:
    """Actuator state over the last sub-step of the tick (left limit at ``t_s``)."""

    t_s: float
    gimbal_x_rad: float  # deflection of the thrust vector about body x
    gimbal_y_rad: float  # deflection about body y
    wheel_speed_rad_s: float  # relative to the body
    wheel_torque_nm: float  # on the body, body z
    thrust_ascent_n: float
    thrust_landing_n: float
    impulse_ascent_ns: float  # delivered so far
    impulse_landing_ns: float

    @property
    def gimbal_rad(self) -> np.ndarray:
        """``[gimbal_x_rad, gimbal_y_rad]``, rad."""
        return np.array([self.gimbal_x_rad, self.gimbal_y_rad])

    @property
    def thrust_n(self) -> np.ndarray:
        """``[thrust_ascent_n, thrust_landing_n]``, N."""
        return np.array([self.thrust_ascent_n, self.thrust_landing_n])


@dataclass(frozen=True)
class TickOutput:
    """What one tick produces.

    ``t_s`` is the tick end ``t_k+1`` (the sim clock); ``truth.t_s`` equals it except on the final tick of
    a flight that ended by touchdown, where truth is the state at the touchdown instant. ``imu`` and
    ``baro`` hold the samples stamped in ``(t_k, t_k+1]`` (up to touchdown). ``gnss`` holds the fixes
    *published* in ``(t_k, t_k+1]`` (measured ``gnss.latency_s`` earlier, up to touchdown; empty when the
    receiver is disabled).
    """

    t_s: float
    imu: list[ImuSample]
    baro: list[BaroSample]
    truth: Truth
    actuators: Actuators
    events: list[Event]
    done: bool
    gnss: list[GnssSample] = field(default_factory=list)


def _curve(motor: EngMotor | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if motor is None:
        z = np.array([0.0, 1.0])
        return z, np.zeros(2), np.zeros(2)
    return (
        np.ascontiguousarray(motor.time_s, dtype=np.float64),
        np.ascontiguousarray(motor.thrust_n, dtype=np.float64),
        np.ascontiguousarray(motor.cum_impulse_ns, dtype=np.float64),
    )


def _check_pivot_below_cg(pivot_from_tail_m: float, mp: np.ndarray, ascent, landing) -> None:
    """Raise ValueError unless the gimbal pivot is aft of every centre of mass the flight can reach.

    The CG is a linear-fractional function of the two motors' remaining propellant, so its extremes over
    the flight are at the corners (each motor full or burnt out).
    """
    ia = [0.0, ascent.total_impulse_ns] if ascent is not None else [0.0]
    il = [0.0, landing.total_impulse_ns] if landing is not None else [0.0]
    cgs = [mass_properties(a, b, mp)[1] for a in ia for b in il]
    lo, hi = min(cgs), max(cgs)
    if pivot_from_tail_m >= lo:
        raise ValueError(
            f"gimbal.pivot_from_tail_m = {pivot_from_tail_m:g} m must be below (aft of) the lowest centre of mass "
            f"of the flight: the CG ranges over [{lo:.4f}, {hi:.4f}] m from the tail"
        )


class Plant:
    """The simulated vehicle.

    Parameters
    ----------
    cfg : VehicleConfig
        Vehicle, actuators, sensors, environment and integration settings.
    ascent : EngMotor or None
        Ascent motor (ignites at ``integration.pad_hold_s``); ``None`` only for tests (no motor carried).
    landing : EngMotor or None
        Landing motor, or ``None`` if not carried.
    seed : int
        Seed of the IMU, baro, wind and GNSS random generators.
    gravity_m_s2 : float
        Gravity; only tests change it (e.g. 0 for torque-free motion). Not a vehicle parameter.
    """

    def __init__(
        self,
        cfg: VehicleConfig,
        ascent: EngMotor | None,
        landing: EngMotor | None,
        seed: int,
        *,
        gravity_m_s2: float = G0,
    ):
        self.cfg = cfg
        self.ascent = ascent
        self.landing = landing
        it = cfg.integration
        self.tick_s = float(it.tick_s)
        self.dt_s = float(it.physics_dt_s)
        if cfg.wheel.inertia_kg_m2 >= cfg.airframe.dry_inertia_axial_kg_m2:
            raise ValueError(
                "wheel.inertia_kg_m2 must be smaller than airframe.dry_inertia_axial_kg_m2 (it is part of it)"
            )
        # spawn(4)[:3] == spawn(3): the GNSS child (always spawned) leaves the IMU/baro/wind streams unchanged
        ss_imu, ss_baro, ss_wind, ss_gnss = np.random.SeedSequence(seed).spawn(4)
        self.imu_model = ImuModel(cfg.imu, cfg.atmosphere.latitude_rad, np.random.default_rng(ss_imu))
        self.baro_model = BaroModel(cfg.baro, cfg.atmosphere, np.random.default_rng(ss_baro))
        self.wind_model = WindModel(cfg.wind, np.random.default_rng(ss_wind), self.tick_s)
        self.gnss_model: GnssModel | None = (
            GnssModel(cfg.gnss, np.random.default_rng(ss_gnss)) if cfg.gnss.enabled else None
        )
        self._gnss_queue: deque[GnssSample] = deque()  # measured, not yet published (publication order)
        self.timing = ActuatorTiming(self.tick_s, cfg.gimbal.delay_s, cfg.gimbal.sample_s, cfg.wheel.delay_s)

        P = np.zeros(dyn.P_SIZE)
        P[dyn.P_G] = gravity_m_s2
        P[dyn.P_GIMBAL_LIMIT] = cfg.gimbal.limit_rad
        P[dyn.P_PIVOT] = cfg.gimbal.pivot_from_tail_m
        P[dyn.P_WHEEL_J] = cfg.wheel.inertia_kg_m2
        P[dyn.P_WHEEL_MAX_TORQUE] = cfg.wheel.max_torque_nm
        P[dyn.P_WHEEL_MAX_SPEED] = cfg.wheel.max_speed_rad_s
        P[dyn.P_PAD_ALT] = cfg.atmosphere.pad_altitude_m
        P[dyn.P_P0] = cfg.atmosphere.sea_level_pressure_pa
        P[dyn.P_T0] = cfg.atmosphere.sea_level_temperature_k
        P[dyn.P_AERO_ON] = 1.0 if cfg.aero_enabled else 0.0
        P[dyn.P_T_IGN_A] = it.pad_hold_s if ascent is not None else math.inf
        P[dyn.P_T_IGN_L] = math.inf
        P[dyn.P_MIS_X], P[dyn.P_MIS_Y] = cfg.gimbal.misalignment_rad
        dyn.set_contact_geometry(P, cfg.airframe)
        self._P = P
        self._MP = massprops_params(
            cfg.airframe, ascent, cfg.ascent_motor.aft_end_from_tail_m, landing, cfg.landing_motor.aft_end_from_tail_m
        )
        _check_pivot_below_cg(cfg.gimbal.pivot_from_tail_m, self._MP, ascent, landing)
        self._at, self._af, self._ac = _curve(ascent)
        self._lt, self._lf, self._lc = _curve(landing)
        self._aero_p = np.ascontiguousarray(aero_params(cfg.airframe), dtype=np.float64)

        self._k = 0  # index of the next tick to run
        self._cmds: list[tuple[float, float, float]] = []  # command of tick k at index k
        self._landing_latched = False
        self._done = False
        self._t_end: float | None = None
        self._flags = np.zeros(dyn.FL_SIZE, dtype=np.int64)
        self._flags[dyn.FL_ON_PAD] = 1
        self._x = np.zeros(dyn.NX)
        self._x[dyn.IX_Q] = 1.0
        self._x[dyn.IX_P + 2] = dyn.cg_from_tail(0.0, P, self._MP, *self._curves())
        self._wind_n = np.zeros(3)
        self._last_u = np.zeros(dyn.NU)
        self._diag = self._evaluate(0.0, self._x, self._last_u)
        self._pending: list[tuple[float, str]] = []  # scheduled (time, event name) of motor events
        if ascent is not None:
            t_ig = float(it.pad_hold_s)
            self._pending += [(t_ig, "ascent_ignition"), (t_ig + ascent.burn_time_s, "ascent_burnout")]
        dist = cfg.disturbance
        self._dist = None
        if dist.start_s >= 0.0 and dist.duration_s > 0.0 and any(dist.moment_nm):
            self._dist = (float(dist.start_s), float(dist.start_s + dist.duration_s), np.asarray(dist.moment_nm))
            self._pending += [(self._dist[0], "disturbance_start"), (self._dist[1], "disturbance_end")]

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_config(cls, cfg: VehicleConfig, config_dir: str | Path, seed: int, **kwargs) -> Plant:
        """Build a plant, loading the motors' .eng files relative to ``config_dir`` (the vehicle file's folder)."""
        ascent, landing = load_motors(cfg, config_dir)
        return cls(cfg, ascent, landing, seed, **kwargs)

    def _curves(self):
        return self._at, self._af, self._ac, self._lt, self._lf, self._lc

    def _evaluate(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        xdot = np.empty(dyn.NX)
        diag = np.empty(dyn.ND)
        on_pad = bool(self._flags[dyn.FL_ON_PAD])
        dyn.evaluate(t, x, u, self._wind_n, on_pad, self._P, self._MP, *self._curves(), self._aero_p, xdot, diag)
        return diag

    def set_state(
        self,
        p_n,
        v_n,
        q_nb=(1.0, 0.0, 0.0, 0.0),
        omega_b=(0.0, 0.0, 0.0),
        wheel_speed_rad_s: float = 0.0,
        airborne: bool = True,
    ) -> None:
        """Replace the current state (tests and scenario starts; call before or between ticks).

        Parameters
        ----------
        p_n : array (3,)
            CG position, m, n.  v_n : array (3,) velocity, m/s, n.
        q_nb : array (4,)
            Attitude (normalised here).  omega_b : array (3,) body rates, rad/s.
        wheel_speed_rad_s : float
            Wheel speed relative to the body, rad/s.
        airborne : bool
            True: free flight (liftoff considered done, apogee and touchdown armed).
        """
        x = np.zeros(dyn.NX)
        x[dyn.SL_P] = p_n
        x[dyn.SL_V] = v_n
        q = np.asarray(q_nb, dtype=np.float64)
        x[dyn.SL_Q] = q / np.linalg.norm(q)
        x[dyn.SL_W] = omega_b
        x[dyn.IX_WS] = wheel_speed_rad_s
        self._x = x
        self._flags[dyn.FL_ON_PAD] = 0 if airborne else 1
        self._flags[dyn.FL_APOGEE_ARMED] = 1 if airborne else 0
        self._flags[dyn.FL_TOUCHDOWN_ARMED] = 1 if airborne else 0
        self._diag = self._evaluate(self.time_s, self._x, self._last_u)

    # ------------------------------------------------------------------ public API
    @property
    def time_s(self) -> float:
        """Current sim time, s (end of the last tick, or the touchdown/timeout instant once done)."""
        if self._t_end is not None:
            return self._t_end
        return self._k * self.tick_s

    @property
    def done(self) -> bool:
        """True once the flight has ended (touchdown or timeout)."""
        return self._done

    @property
    def gnss_undelivered(self) -> list[GnssSample]:
        """GNSS fixes measured but not yet published (still within their latency), oldest first.

        When the flight ends, the fixes left here are never delivered (their publication instant is past the
        last tick), as a real receiver's fixes in flight when the recording stops.
        """
        return list(self._gnss_queue)

    @property
    def state(self) -> np.ndarray:
        """Copy of the raw state vector (layout :mod:`.dynamics`)."""
        return self._x.copy()

    def initial_output(self) -> TickOutput:
        """The state at t = 0 (no sensor samples, no events)."""
        t = self.time_s
        return TickOutput(
            t, [], [], self._truth(t, self._x, self._diag), self._actuators(t, self._x, self._diag), [], False
        )

    def step(self, cmd_moment_b, fire_landing: bool = False) -> TickOutput:
        """Advance one tick ``t_k -> t_k+1``.

        Parameters
        ----------
        cmd_moment_b : array (3,)
            Controller moment command ``u = [u_x, u_y, u_z]`` stamped ``t_k``, N m, body axes (paper §3.1);
            applied through the actuators' delays (eqs. 21, 24).
        fire_landing : bool
            Landing-motor fire command stamped ``t_k`` (latched: a solid motor cannot be stopped).

        Returns
        -------
        TickOutput
        """
        if self._done:
            raise RuntimeError("the flight has ended; no further steps")
        k = self._k
        tick = self.tick_s
        t0 = k * tick
        t1 = (k + 1) * tick
        max_t = self.cfg.integration.max_time_s
        timeout = t1 >= max_t - _TIME_EPS
        if timeout:
            t1 = max(max_t, t0 + _TIME_EPS)
        u = np.asarray(cmd_moment_b, dtype=np.float64)
        self._cmds.append((float(u[0]), float(u[1]), float(u[2])))
        events: list[Event] = []

        if fire_landing and not self._landing_latched:
            self._landing_latched = True
            if self.landing is not None:
                t_ig = t0 + self.cfg.landing_motor.ignition_delay_s
                self._P[dyn.P_T_IGN_L] = t_ig
                self._pending += [(t_ig, "landing_ignition"), (t_ig + self.landing.burn_time_s, "landing_burnout")]
                events.append(
                    Event(
                        t0,
                        "landing_fire_command",
                        f"landing motor fire command; ignition at {t_ig:.3f} s",
                        {"ignition_t_s": t_ig},
                    )
                )
            else:
                events.append(
                    Event(t0, "landing_fire_command", "landing motor fire command ignored: no landing motor", {})
                )

        # breakpoints in (t0, t1]
        imu_t = sample_times(t0, t1, self.cfg.imu.rate_hz)
        baro_t = sample_times(t0, t1, self.cfg.baro.rate_hz)
        gnss_t = self.gnss_model.measurement_times(t0, t1) if self.gnss_model is not None else np.empty(0)
        cand = [t1, *imu_t.tolist(), *baro_t.tolist(), *gnss_t.tolist(), *self.timing.switch_times(k)]
        for tp, _name in self._pending:
            if t0 + _TIME_EPS < tp < t1 - _TIME_EPS:
                cand.append(tp)
        cand.sort()
        bp = [t0]
        for c in cand:
            if c > bp[-1] + _TIME_EPS and c <= t1 + _TIME_EPS:
                bp.append(c)
        bp[-1] = t1
        t_bp = np.array(bp)
        nb = len(bp) - 1

        # delayed commands per segment (eq. 21 for the gimbal, continuous delay for the wheel)
        seg_u = np.zeros((nb, dyn.NU))
        timing = self.timing
        cmds = self._cmds
        for i in range(nb):
            tm = 0.5 * (bp[i] + bp[i + 1])
            jg = timing.gimbal_source(tm)
            jw = timing.wheel_source(tm)
            cg_ = cmds[jg] if jg >= 0 else (0.0, 0.0, 0.0)
            seg_u[i, 0] = cg_[0]
            seg_u[i, 1] = cg_[1]
            seg_u[i, 2] = cmds[jw][2] if jw >= 0 else 0.0
            if self._dist is not None and self._dist[0] <= tm < self._dist[1]:
                seg_u[i, dyn.U_DX : dyn.U_DZ + 1] = self._dist[2]

        # wind, held over the tick
        x = self._x
        v = x[dyn.SL_V]
        air = v - self._wind_n
        airspeed = math.sqrt(air[0] * air[0] + air[1] * air[1] + air[2] * air[2])
        self._wind_n = np.asarray(self.wind_model.step(t0, float(x[dyn.IX_P + 2]), airspeed), dtype=np.float64)

        X_out = np.empty((nb, dyn.NX))
        D_out = np.empty((nb, dyn.ND))
        ev = np.empty(dyn.EV_SIZE)
        status = dyn.integrate_tick(
            x,
            t_bp,
            seg_u,
            self._wind_n,
            self._flags,
            self._P,
            self._MP,
            *self._curves(),
            self._aero_p,
            self.dt_s,
            X_out,
            D_out,
            ev,
        )
        n_done = int(ev[dyn.EV_N_DONE])
        touchdown = status == 1
        t_last = float(ev[dyn.EV_TOUCHDOWN_T]) if touchdown else t1
        x_last = X_out[n_done - 1]
        d_last = D_out[n_done - 1]

        # sensor samples at their instants (rows of the breakpoint grid)
        imu: list[ImuSample] = []
        baro: list[BaroSample] = []
        for ts in imu_t:
            i = int(np.searchsorted(t_bp, ts - _TIME_EPS)) - 1
            if i >= n_done or (touchdown and i == n_done - 1):
                break
            xi = X_out[i]
            g, a = self.imu_model.sample(xi[dyn.SL_Q], xi[dyn.SL_W], D_out[i, dyn.DG_SF_B : dyn.DG_SF_B + 3])
            imu.append(ImuSample(float(ts), g, a))
        for ts in baro_t:
            i = int(np.searchsorted(t_bp, ts - _TIME_EPS)) - 1
            if i >= n_done or (touchdown and i == n_done - 1):
                break
            baro.append(BaroSample(float(ts), float(self.baro_model.sample(float(X_out[i, dyn.IX_P + 2])))))
        gnss: list[GnssSample] = []
        if self.gnss_model is not None:
            gm = self.gnss_model
            for ts in gnss_t:
                i = int(np.searchsorted(t_bp, ts - _TIME_EPS)) - 1
                if i >= n_done or (touchdown and i == n_done - 1):
                    break  # measured after touchdown: dropped
                pm, vm = gm.sample(X_out[i, dyn.SL_P], X_out[i, dyn.SL_V])
                self._gnss_queue.append(GnssSample(float(ts), gm.publish_time(ts), pm, vm))
            # publication instants increase with the measurement instants (constant latency): pop from the left
            q = self._gnss_queue
            while q and q[0].publish_t_s <= t1 + _TIME_EPS:
                gnss.append(q.popleft())

        # events
        if not math.isnan(ev[dyn.EV_LIFTOFF_T]):
            tl = float(ev[dyn.EV_LIFTOFF_T])
            d_l = self._evaluate(tl, x, seg_u[0])
            vals = {
                "thrust_n": float(d_l[dyn.DG_THRUST_A] + d_l[dyn.DG_THRUST_L]),
                "weight_n": float(d_l[dyn.DG_MASS] * self._P[dyn.P_G]),
                "mass_kg": float(d_l[dyn.DG_MASS]),
            }
            events.append(Event(tl, "liftoff", f"liftoff at {tl:.4f} s", vals))
        if not math.isnan(ev[dyn.EV_APOGEE_T]):
            ta = float(ev[dyn.EV_APOGEE_T])
            za = float(ev[dyn.EV_APOGEE_Z])
            events.append(Event(ta, "apogee", f"apogee {za:.2f} m at {ta:.3f} s", {"altitude_m": za}))
        keep = []
        for tp, name in self._pending:
            if tp <= t_last + _TIME_EPS:
                events.append(self._motor_event(tp, name, X_out, D_out, t_bp, n_done))
            else:
                keep.append((tp, name))
        self._pending = keep
        if touchdown:
            events.append(self._touchdown_event(t_last, x_last))
        elif timeout:
            events.append(
                Event(
                    t_last,
                    "timeout",
                    f"no touchdown by max_time_s = {max_t:g} s",
                    {"altitude_m": float(x_last[dyn.IX_P + 2])},
                )
            )
        events.sort(key=lambda e: e.t_s)

        self._x = x_last.copy()
        self._diag = d_last.copy()
        self._last_u = seg_u[n_done - 1].copy()
        self._k = k + 1
        if touchdown or timeout:
            self._done = True
            self._t_end = t_last
        return TickOutput(
            t1,
            imu,
            baro,
            self._truth(t_last, self._x, self._diag),
            self._actuators(t_last, self._x, self._diag),
            events,
            self._done,
            gnss,
        )

    # ------------------------------------------------------------------ helpers
    def _motor_event(self, tp: float, name: str, X_out, D_out, t_bp, n_done) -> Event:
        i = min(max(int(np.searchsorted(t_bp, tp - _TIME_EPS)) - 1, 0), n_done - 1)
        z = float(X_out[i, dyn.IX_P + 2])
        vals = {"altitude_m": z, "vertical_speed_m_s": float(X_out[i, dyn.IX_V + 2])}
        if name.endswith("burnout"):
            motor = self.ascent if name.startswith("ascent") else self.landing
            vals["impulse_ns"] = float(motor.total_impulse_ns) if motor is not None else 0.0
        return Event(tp, name, f"{name.replace('_', ' ')} at {tp:.3f} s", vals)

    def _touchdown_event(self, t: float, x: np.ndarray) -> Event:
        v = x[dyn.SL_V]
        _h, v_contact, contact_from_tail = dyn.contact_point(t, x, self._P, self._MP, *self._curves())
        speed = float(np.linalg.norm(v))
        tilt = float(tilt_angle(x[dyn.SL_Q]))
        legs = self.cfg.legs
        verdict = []
        if speed > legs.touchdown_speed_limit_m_s:
            verdict.append("hard")
        if tilt > legs.touchdown_tilt_limit_rad:
            verdict.append("tipped over")
        word = ", ".join(verdict) if verdict else "soft"
        vals = {
            "vertical_speed_m_s": float(v[2]),
            "horizontal_speed_m_s": float(math.hypot(v[0], v[1])),
            "speed_m_s": speed,
            "contact_vertical_speed_m_s": float(v_contact),  # of the airframe's lowest point
            "contact_from_tail_m": float(contact_from_tail),  # where it touched (0 tail rim .. nose tip)
            "tilt_rad": tilt,
            "x_m": float(x[dyn.IX_P]),
            "y_m": float(x[dyn.IX_P + 1]),
            "omega_rad_s": float(np.linalg.norm(x[dyn.SL_W])),
            "hard": 1.0 if speed > legs.touchdown_speed_limit_m_s else 0.0,
            "tipped": 1.0 if tilt > legs.touchdown_tilt_limit_rad else 0.0,
            "verdict": word,
        }
        msg = f"touchdown ({word}) at {t:.4f} s: speed {speed:.2f} m/s, tilt {math.degrees(tilt):.1f} deg"
        return Event(t, "touchdown", msg, vals)

    def _truth(self, t: float, x: np.ndarray, d: np.ndarray) -> Truth:
        return Truth(
            t_s=t,
            p_n=x[dyn.SL_P].copy(),
            v_n=x[dyn.SL_V].copy(),
            q_nb=x[dyn.SL_Q].copy(),
            omega_b=x[dyn.SL_W].copy(),
            a_n=d[dyn.DG_A_N : dyn.DG_A_N + 3].copy(),
            specific_force_b=d[dyn.DG_SF_B : dyn.DG_SF_B + 3].copy(),
            mass_kg=float(d[dyn.DG_MASS]),
            cg_from_tail_m=float(d[dyn.DG_CG]),
            inertia_b_kg_m2=np.array([d[dyn.DG_IT], d[dyn.DG_IT], d[dyn.DG_IA]]),
            on_pad=bool(self._flags[dyn.FL_ON_PAD]),
            wind_n=self._wind_n.copy(),
        )

    def _actuators(self, t: float, x: np.ndarray, d: np.ndarray) -> Actuators:
        return Actuators(
            t_s=t,
            gimbal_x_rad=float(d[dyn.DG_GIMBAL_X]),
            gimbal_y_rad=float(d[dyn.DG_GIMBAL_Y]),
            wheel_speed_rad_s=float(x[dyn.IX_WS]),
            wheel_torque_nm=float(d[dyn.DG_WHEEL_TORQUE]),
            thrust_ascent_n=float(d[dyn.DG_THRUST_A]),
            thrust_landing_n=float(d[dyn.DG_THRUST_L]),
            impulse_ascent_ns=float(d[dyn.DG_IMPULSE_A]),
            impulse_landing_ns=float(d[dyn.DG_IMPULSE_L]),
        )
