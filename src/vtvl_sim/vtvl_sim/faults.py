"""Sensor faults injected into the plant's tick outputs, seeded and deterministic (ROS-free).

:class:`SensorFaults` takes the parsed :class:`vtvl_common.faults.FaultSpec` list of a run and rewrites each
:class:`~vtvl_sim.plant.TickOutput`'s IMU, barometer, GNSS and rangefinder samples *after* the plant made them
and *before* anyone sees them: the sim node publishes (and the recorder records) what the faulty sensor said,
the in-process runner feeds the same to the navigation; the truth is untouched. Both call
:meth:`SensorFaults.apply` in the tick order, so a graph run and an in-process run of one seed see the same faulty
samples.

Kinds (``docs/faults.md`` has the expected behaviour of each): ``off`` (no samples), ``stuck`` (the last value
before the fault, repeated with fresh stamps), ``nan``, ``garbage`` (each value a uniform draw in ±10× the
sensor's range), ``bias`` (``+SIZE``), ``noise`` (white noise scaled by ``SIZE``: an independent
``N(0, (SIZE² − 1) σ²)`` added), ``delayed`` (released ``SIZE`` s late with its measurement stamp),
``intermittent`` (each sample dropped with probability ``SIZE``). A fault on one axis (``gyro.z``) touches that
axis only (``off``/``delayed``/``intermittent`` act on the whole sample: a message carries all axes).

A fault's start may be a flight event (``apogee+0.5``): the event times are taken from the outputs as they come
(an output's events before its samples, so the samples of the tick an event happens in are already affected).
Randomness (garbage, extra noise, drops) comes from a stream of its own, ``SeedSequence([seed, FAULT_STREAM])``:
the plant's streams are untouched, so a run with a fault differs from the same seed without it only by the fault.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from typing import Any

import numpy as np

from vtvl_common.faults import FaultSpec
from vtvl_common.samples import BaroSample, ImuSample, RangeSample

__all__ = ["SensorFaults", "FAULT_STREAM", "FaultRecord"]

FAULT_STREAM = 0xFA17  # entropy tag of the fault stream (independent of the plant's)


class FaultRecord(dict):
    """What the injector did: ``{"t_s", "fault", "what"}`` ("start" / "end"); a dict so it goes to JSON as is."""


def _sensor_scale(vehicle, sensor: str) -> tuple[float, float]:
    """(noise std, range) of a sensor: the size of its garbage and the σ its ``noise`` fault scales."""
    if sensor == "gyro":
        return vehicle.imu.gyro_noise_std_rad_s, vehicle.imu.gyro_range_rad_s
    if sensor == "accel":
        return vehicle.imu.accel_noise_std_m_s2, vehicle.imu.accel_range_m_s2
    if sensor == "baro":
        return vehicle.baro.noise_std_pa, 2.0e4
    if sensor == "gnss":
        return vehicle.gnss.horizontal_std_m, 1.0e3
    return vehicle.rangefinder.noise_std_m, vehicle.rangefinder.max_range_m


class SensorFaults:
    """Applies the sensor faults of a run to its tick outputs (module docstring).

    Parameters
    ----------
    specs : list of FaultSpec
        The run's faults; those that are not sensor faults are ignored here.
    vehicle : VehicleConfig
        For the sensors' noise and ranges.
    seed : int
        Run seed (the fault stream is ``SeedSequence([seed, FAULT_STREAM])``).
    """

    def __init__(self, specs: list[FaultSpec], vehicle: Any, seed: int):
        self.specs = [s for s in specs if s.sensor is not None]
        self.vehicle = vehicle
        self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), FAULT_STREAM]))
        self.events: dict[str, float] = {}
        self.records: list[FaultRecord] = []
        self._state: dict[int, bool] = {}
        self._last: dict[str, Any] = {}  # the last good (pre-fault) sample of each sensor
        self._held: dict[str, deque] = {s: deque() for s in ("imu", "baro", "gnss", "range")}

    def __bool__(self) -> bool:
        return bool(self.specs)

    # -----------------------------------------------------------------------------------------------------
    def _active(self, sensor: str, t: float) -> list[FaultSpec]:
        return [s for s in self.specs if s.sensor == sensor and s.active(t, self.events)]

    def _note(self, t_out: float) -> None:
        for i, s in enumerate(self.specs):
            t0 = s.start_time(self.events)
            on = t0 is not None and t0 <= t_out < t0 + s.duration_s
            if on != self._state.get(i, False):
                self._state[i] = on
                t = t0 if on else t0 + s.duration_s
                self.records.append(FaultRecord(t_s=float(t), fault=s.text, what="start" if on else "end"))

    def _vector(self, sensor: str, faults: list[FaultSpec], value: np.ndarray) -> np.ndarray | None:
        """A 3-vector reading through the active faults (None: dropped)."""
        sigma, rng_ = _sensor_scale(self.vehicle, sensor)
        v = np.array(value, dtype=float)
        for f in faults:
            mask = np.zeros(3, dtype=bool)
            if f.axis is None:
                mask[:] = True
            else:
                mask[f.axis] = True
            if f.kind == "off":
                return None
            if f.kind == "intermittent":
                if self.rng.random() < f.size:
                    return None
            elif f.kind == "stuck":
                last = self._last.get(sensor)
                if last is not None:
                    v[mask] = np.asarray(last, dtype=float)[mask]
            elif f.kind == "nan":
                v[mask] = math.nan
            elif f.kind == "garbage":
                v[mask] = self.rng.uniform(-10.0 * rng_, 10.0 * rng_, size=3)[mask]
            elif f.kind == "bias":
                v[mask] += f.size
            elif f.kind == "noise":
                v[mask] += self.rng.normal(0.0, sigma * math.sqrt(max(f.size**2 - 1.0, 0.0)), size=3)[mask]
        return v

    def _scalar(self, sensor: str, faults: list[FaultSpec], value: float) -> float | None:
        out = self._vector(sensor, faults, np.array([value, value, value]))
        return None if out is None else float(out[0])

    def _delay(self, sensor: str, t: float) -> float:
        return max([f.size for f in self._active(sensor, t) if f.kind == "delayed"], default=0.0)

    # -----------------------------------------------------------------------------------------------------
    def apply(self, out):
        """The output with its sensor samples through the active faults (the output itself if none apply)."""
        for ev in out.events:
            self.events.setdefault(ev.name, float(ev.t_s))
        if not self.specs:
            return out
        self._note(float(out.t_s))
        for s in out.imu:
            t = float(s.t_s)
            fg, fa = self._active("gyro", t), self._active("accel", t)
            g = self._vector("gyro", fg, s.gyro_rad_s) if fg else np.asarray(s.gyro_rad_s, dtype=float)
            a = self._vector("accel", fa, s.accel_m_s2) if fa else np.asarray(s.accel_m_s2, dtype=float)
            if not fg:
                self._last["gyro"] = np.array(s.gyro_rad_s, dtype=float)
            if not fa:
                self._last["accel"] = np.array(s.accel_m_s2, dtype=float)
            if g is not None and a is not None:
                self._held["imu"].append((t + max(self._delay("gyro", t), self._delay("accel", t)), ImuSample(t, g, a)))
        for s in out.baro:
            t = float(s.t_s)
            f = self._active("baro", t)
            p = self._scalar("baro", f, s.pressure_pa) if f else float(s.pressure_pa)
            if not f:
                self._last["baro"] = np.full(3, float(s.pressure_pa))
            if p is not None:
                self._held["baro"].append((t + self._delay("baro", t), BaroSample(t, p)))
        for s in getattr(out, "range", ()):
            t = float(s.t_s)
            f = self._active("range", t)
            r = self._scalar("range", f, s.range_m) if f else float(s.range_m)
            if not f:
                self._last["range"] = np.full(3, float(s.range_m))
            if r is not None:
                self._held["range"].append((t + self._delay("range", t), RangeSample(t, r)))
        for s in getattr(out, "gnss", ()):
            t = float(s.t_s)
            f = self._active("gnss", t)
            if f:
                p = self._vector("gnss", f, s.p_n)
                s = None if p is None else s._replace(p_n=p, v_n=self._gnss_velocity(f, s.v_n))
            else:
                self._last["gnss"] = np.array(s.p_n, dtype=float)
                self._last["gnss_v"] = np.array(s.v_n, dtype=float)
            if s is not None:
                t_pub = float(s.publish_t_s) + self._delay("gnss", t)
                self._held["gnss"].append((t_pub, s._replace(publish_t_s=t_pub)))
        t_out = float(out.t_s)
        rel = {k: self._release(k, t_out, out.done) for k in self._held}
        return replace(out, imu=rel["imu"], baro=rel["baro"], range=rel["range"], gnss=rel["gnss"])

    def _gnss_velocity(self, faults: list[FaultSpec], v_n) -> np.ndarray:
        """The velocity of a faulty fix: stuck, NaN, garbage and extra noise act on it too; a bias is a position's."""
        sigma = self.vehicle.gnss.velocity_std_m_s
        v = np.array(v_n, dtype=float)
        for f in faults:
            if f.kind == "stuck" and self._last.get("gnss_v") is not None:
                v = self._last["gnss_v"].copy()
            elif f.kind == "nan":
                v[:] = math.nan
            elif f.kind == "garbage":
                v = self.rng.uniform(-100.0, 100.0, size=3)
            elif f.kind == "noise":
                v += self.rng.normal(0.0, sigma * math.sqrt(max(f.size**2 - 1.0, 0.0)), size=3)
        return v

    def _release(self, key: str, t_out: float, done: bool) -> list:
        """Samples due by this output's time (all of them on the final output: nothing recorded is lost)."""
        q, out = self._held[key], []
        while q and (done or q[0][0] <= t_out + 1e-12):
            out.append(q.popleft()[1])
        if len(q) > 1 and any(q[i][0] > q[i + 1][0] for i in range(len(q) - 1)):
            items = sorted(q, key=lambda it: it[0])
            q.clear()
            q.extend(items)
        return out
