"""Flight summary accumulated from the plant's tick outputs (ROS-free; used by the sim node and the
in-process runner alike)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vtvl_common import verdict as vd
from vtvl_common.quaternion import tilt_angle
from vtvl_common.vehicle.config import VehicleConfig

__all__ = ["FlightSummary"]


class FlightSummary:
    """Apogee, first contact, the end and its verdict, events and faults of one flight."""

    def __init__(self, cfg: VehicleConfig):
        self.cfg = cfg
        self.apogee_m = 0.0
        self.apogee_t_s = 0.0
        self.max_speed_m_s = 0.0
        self.max_tilt_rad = 0.0
        self.sim_time_s = 0.0
        self.events: list[dict[str, Any]] = []
        self.faults: list[dict[str, Any]] = []
        self.injected: list[dict[str, Any]] = []  # injected faults' start and end (vtvl_sim.faults)
        self.touchdown: dict[str, Any] | None = None  # values of the first contact
        self.end: dict[str, Any] | None = None  # values of the flight_end event
        self.end_reason = "running"
        # the landing burn's thrust, and its part along the body axis (the gimbal turns the rest off it)
        self._burn_thrust = 0.0
        self._burn_axial = 0.0
        self._burn_ticks = 0
        self._burn_at_limit = 0

    def update(self, out: Any) -> None:
        """Take one tick output (``out.truth``, ``out.events``)."""
        tr = out.truth
        self.sim_time_s = float(tr.t_s)
        z = float(tr.p_n[2])
        if z > self.apogee_m:
            self.apogee_m, self.apogee_t_s = z, float(tr.t_s)
        self.max_speed_m_s = max(self.max_speed_m_s, float(np.linalg.norm(tr.v_n)))
        self.max_tilt_rad = max(self.max_tilt_rad, float(tilt_angle(np.asarray(tr.q_nb, dtype=float))))
        act = getattr(out, "actuators", None)
        if act is not None and act.thrust_landing_n > 0.0:
            # theta_x = atan2(-f_y, f_z), theta_y = atan2(f_x, f_z): the axial share f_z / |f| of the thrust
            tx, ty = math.tan(act.gimbal_x_rad), math.tan(act.gimbal_y_rad)
            axial = 1.0 / math.sqrt(1.0 + tx * tx + ty * ty)
            self._burn_thrust += act.thrust_landing_n
            self._burn_axial += act.thrust_landing_n * axial
            self._burn_ticks += 1
            self._burn_at_limit += math.acos(min(axial, 1.0)) >= 0.98 * self.cfg.gimbal.limit_rad
        for ev in out.events:
            self.add_event(ev.t_s, ev.name, ev.message, ev.values)

    def add_event(self, t_s: float, name: str, message: str, values: dict[str, Any]) -> None:
        """Record an event (plant or lockstep)."""
        rec = {"t_s": float(t_s), "name": name, "message": message, "values": _plain(values)}
        self.events.append(rec)
        if name == "fault":
            self.faults.append(rec)
        elif name in ("fault_start", "fault_end"):
            self.injected.append(rec)
        elif name == "touchdown":
            self.touchdown = rec["values"]
        elif name == vd.END_EVENT:
            self.end = rec["values"]
            self.end_reason = str(values.get("reason", "?"))
        elif name == "apogee" and "altitude_m" in values:
            # the plant locates apogee within the step; prefer it to the tick sample
            self.apogee_m = max(self.apogee_m, float(values["altitude_m"]))
            self.apogee_t_s = float(t_s)

    def finish(self, wall_time_s: float, aborted: bool = False, **extra: Any) -> dict[str, Any]:
        """The summary as a JSON-ready dict."""
        if aborted:
            self.end_reason = "aborted"
        td = self.touchdown or {}
        end = self.end or {}
        res = {
            "end_reason": self.end_reason,
            "completed": self.end is not None,
            "apogee_m": self.apogee_m,
            "apogee_t_s": self.apogee_t_s,
            "max_speed_m_s": self.max_speed_m_s,
            "max_tilt_deg": math.degrees(self.max_tilt_rad),
            "touchdown_speed_m_s": td.get("speed_m_s"),
            "touchdown_vertical_speed_m_s": td.get("vertical_speed_m_s"),
            "touchdown_horizontal_speed_m_s": td.get("horizontal_speed_m_s"),
            "touchdown_tilt_deg": math.degrees(td["tilt_rad"]) if "tilt_rad" in td else None,
            "touchdown_position_m": [td.get("x_m"), td.get("y_m")] if "x_m" in td else None,
            "touchdown_thrust_n": td.get("thrust_n"),
            "touchdown_after_landing_burnout_s": td.get("after_landing_burnout_s"),
            "touchdown_by": td.get("by"),
            "landing": end.get("verdict"),
            "relifts": int(end.get("relifts", 0)),
            "final_position_m": [end.get("final_x_m"), end.get("final_y_m")] if "final_x_m" in end else None,
            "final_tilt_deg": math.degrees(end["final_tilt_rad"]) if "final_tilt_rad" in end else None,
            "miss_m": end.get("miss_m"),
            # what the gimbal cost the landing burn: 1 - (thrust along the body axis) / thrust, over the burn's
            # ticks, and the share of those ticks with the gimbal at its limit (None: no landing burn)
            "landing_gimbal_loss": 1.0 - self._burn_axial / self._burn_thrust if self._burn_thrust > 0 else None,
            "landing_gimbal_at_limit": self._burn_at_limit / self._burn_ticks if self._burn_ticks else None,
            "sim_time_s": self.sim_time_s,
            "wall_time_s": wall_time_s,
            "real_time_factor": self.sim_time_s / wall_time_s if wall_time_s > 0 else None,
            "faults": self.faults,
            "injected_faults": self.injected,
            "events": self.events,
        }
        res.update(extra)
        return res

    @staticmethod
    def one_line(res: dict[str, Any]) -> str:
        """Human summary line."""
        td = res.get("touchdown_speed_m_s")
        tds = f"touchdown {td:.2f} m/s, tilt {res['touchdown_tilt_deg']:.1f} deg" if td is not None else "no touchdown"
        if res.get("miss_m") is not None:
            tds += f", {res['miss_m']:.1f} m from the pad"
        return (
            f"{res.get('landing') or res['end_reason']}: apogee {res['apogee_m']:.1f} m at "
            f"{res['apogee_t_s']:.2f} s, {tds}; "
            f"{res['sim_time_s']:.2f} s sim in {res['wall_time_s']:.2f} s wall "
            f"({res['real_time_factor'] or 0:.1f}x real time), {len(res['faults'])} fault(s)"
        )


def _plain(values: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in values.items():
        if isinstance(v, (np.floating, np.integer)):
            v = v.item()
        elif isinstance(v, np.ndarray):
            v = v.tolist()
        out[k] = v
    return out
