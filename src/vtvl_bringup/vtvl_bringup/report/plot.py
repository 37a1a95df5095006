"""Flight plots from a bag: one PNG per quantity plus a 2x3 overview (ROS-free, matplotlib Agg).

Reads /truth/odom (nav_msgs/Odometry), /truth/actuators (sensor_msgs/JointState, joints gimbal_x,
gimbal_y [position = gimbal angle, rad], wheel [velocity = wheel speed rad/s, effort = wheel torque N·m],
ascent_motor and landing_motor [effort = thrust N]), /vehicle/events (diagnostic_msgs/DiagnosticArray),
/imu, /baro and, if present, /range, /nav/odom (drawn dashed against the truth) and /guidance/status (the flight phases,
shaded on the altitude plots). Every time axis is sim time in
seconds; events are vertical lines labelled with the event name.

Attitude angles: q_nb = Rz(yaw) Ry(pitch) Rx(roll) (body x right, y forward, z toward the nose; the
identity is upright), so roll and pitch are rotations about the body x and y axes and yaw is the spin
about the centre line; tilt = angle between the body z axis and the vertical (independent of Euler
convention and never singular).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from vtvl_bringup.record import bag as bagmod

__all__ = ["Flight", "attitude_angles", "figures", "load_flight", "plot_bag"]

GIMBAL_JOINTS = ("gimbal_x", "gimbal_y")
WHEEL_JOINT = "wheel"
MOTOR_JOINTS = ("ascent_motor", "landing_motor")


@dataclass
class Flight:
    """Everything the plots need, as arrays (missing topics give empty arrays / dicts)."""

    truth: dict[str, np.ndarray]
    nav: dict[str, np.ndarray]
    actuators: dict
    imu: dict[str, np.ndarray]
    baro: dict[str, np.ndarray]
    events: list[bagmod.Event] = field(default_factory=list)
    name: str = ""
    range: dict[str, np.ndarray] = field(default_factory=dict)
    phases: list[tuple[float, float, str]] = field(default_factory=list)  # guidance's (t0, t1, phase)
    detections: list[dict] = field(default_factory=list)  # the GNC nodes' /gnc/events


def load_flight(bag: str | os.PathLike) -> Flight:
    """Decode the topics the plots use (tolerates crash-truncated bags and absent topics)."""
    topics = bagmod.read_info(bag).topics

    def odom(topic):
        return bagmod.odometry_arrays(bag, topic) if topic in topics else {}

    return Flight(
        truth=odom("/truth/odom"),
        nav=odom("/nav/odom"),
        actuators=bagmod.joint_state_arrays(bag)
        if "/truth/actuators" in topics
        else {"t_s": np.zeros(0), "joints": {}},
        imu=bagmod.imu_arrays(bag) if "/imu" in topics else {},
        baro=bagmod.fluid_pressure_arrays(bag) if "/baro" in topics else {},
        events=bagmod.events(bag) if "/vehicle/events" in topics else [],
        name=Path(bag).name,
        range=bagmod.range_arrays(bag) if "/range" in topics else {},
        phases=bagmod.phase_spans(bag) if "/guidance/status" in topics else [],
        detections=bagmod.detections(bag) if "/gnc/events" in topics else [],
    )


def attitude_angles(q_nb: np.ndarray) -> dict[str, np.ndarray]:
    """Roll, pitch, yaw (ZYX, yaw unwrapped) and tilt, rad, from q_nb (N,4) [w,x,y,z] body->n."""
    q = np.asarray(q_nb, dtype=float).reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    r00 = 1 - 2 * (y * y + z * z)
    r10 = 2 * (x * y + w * z)
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    return {
        "roll_rad": np.arctan2(r21, r22),
        "pitch_rad": -np.arcsin(np.clip(r20, -1.0, 1.0)),
        "yaw_rad": np.unwrap(np.arctan2(r10, r00)) if len(q) else np.zeros(0),
        "tilt_rad": np.arccos(np.clip(r22, -1.0, 1.0)),
    }


# ---------------------------------------------------------------------------------------------------


def _mark_events(ax, events, labels: bool = True) -> None:
    for ev in events:
        ax.axvline(ev.t_s, color="0.35", lw=0.8, ls=":", gid=f"event:{ev.name}")
        if labels:
            ax.text(
                ev.t_s,
                1.0,
                f" {ev.name}",
                transform=ax.get_xaxis_transform(),
                rotation=90,
                va="top",
                ha="right",
                fontsize=7,
                color="0.25",
                gid=f"event-label:{ev.name}",
            )


#: shading of the flight phases (guidance's /guidance/status)
PHASE_COLORS = {
    "PAD": "0.85",
    "ASCENT": "tab:orange",
    "COAST": "tab:blue",
    "DESCENT": "tab:purple",
    "LANDING_BURN": "tab:red",
    "TOUCHDOWN": "tab:green",
    "ABORT": "black",
}


def _shade_phases(ax, phases) -> None:
    seen = set()
    for t0, t1, ph in phases:
        ax.axvspan(
            t0,
            t1,
            color=PHASE_COLORS.get(ph, "0.6"),
            alpha=0.12,
            lw=0,
            label=None if ph in seen else ph.lower().replace("_", " "),
            gid=f"phase:{ph}",
        )
        seen.add(ph)


def _finish(ax, ylabel, events, labels=True, legend=True) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    _mark_events(ax, events, labels)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")


def _has(d, key="t_s") -> bool:
    return bool(d) and key in d and len(d[key]) > 0


def _fig_altitude(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    if _has(f.truth):
        ax.plot(f.truth["t_s"], f.truth["p_n"][:, 2], label="truth z")
    if _has(f.nav):
        ax.plot(f.nav["t_s"], f.nav["p_n"][:, 2], "--", label="nav z")
    _shade_phases(ax, f.phases)
    ax.set_title("Altitude above pad" + (" (shaded: flight phases)" if f.phases else ""))
    _finish(ax, "z [m]", f.events, labels)
    return fig


def _fig_velocity(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    if _has(f.truth):
        t, v = f.truth["t_s"], f.truth["v_n"]
        for i, c in enumerate("ENU"):
            ax.plot(t, v[:, i], label=f"v_{c}")
        ax.plot(t, np.linalg.norm(v, axis=1), "k", lw=1.2, label="speed")
    if _has(f.nav):
        ax.plot(f.nav["t_s"], f.nav["v_n"][:, 2], "--", label="nav v_U")
    ax.set_title("Velocity (n = ENU)")
    _finish(ax, "[m/s]", f.events, labels)
    return fig


def _fig_attitude(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    if _has(f.truth):
        a = attitude_angles(f.truth["q_nb"])
        t = f.truth["t_s"]
        ax.plot(t, np.degrees(a["tilt_rad"]), "k", lw=1.2, label="tilt")
        ax.plot(t, np.degrees(a["roll_rad"]), label="roll (about x_b)")
        ax.plot(t, np.degrees(a["pitch_rad"]), label="pitch (about y_b)")
        ax.plot(t, np.degrees(a["yaw_rad"]), label="yaw (about z_b)")
    ax.set_title("Attitude")
    _finish(ax, "[deg]", f.events, labels)
    return fig


def _fig_gimbal(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    j = f.actuators.get("joints", {})
    for name in GIMBAL_JOINTS:
        if name in j:
            ax.plot(f.actuators["t_s"], np.degrees(j[name]["position"]), label=name)
    ax.set_title("Gimbal angles")
    _finish(ax, "[deg]", f.events, labels)
    return fig


def _fig_wheel(f: Flight, labels=True):
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6), constrained_layout=True)
    j = f.actuators.get("joints", {})
    if WHEEL_JOINT in j:
        a1.plot(f.actuators["t_s"], j[WHEEL_JOINT]["velocity"], label="wheel speed")
        a2.plot(f.actuators["t_s"], j[WHEEL_JOINT]["effort"], color="C1", label="wheel torque")
    a1.set_title("Reaction wheel")
    _finish(a1, "speed [rad/s]", f.events, labels)
    _finish(a2, "torque [N·m]", f.events, False)
    a2.set_xlabel("sim time [s]")
    return fig


def _fig_thrust(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    j = f.actuators.get("joints", {})
    for name in MOTOR_JOINTS:
        if name in j:
            ax.plot(f.actuators["t_s"], j[name]["effort"], label=name)
    ax.set_title("Thrust per motor")
    _finish(ax, "[N]", f.events, labels)
    return fig


def _fig_imu(f: Flight, labels=True):
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6), constrained_layout=True)
    if _has(f.imu):
        for i, c in enumerate("xyz"):
            a1.plot(f.imu["t_s"], f.imu["gyro_rad_s"][:, i], lw=0.7, label=f"ω_{c}")
            a2.plot(f.imu["t_s"], f.imu["accel_m_s2"][:, i], lw=0.7, label=f"f_{c}")
    a1.set_title("IMU (body axes)")
    _finish(a1, "gyro [rad/s]", f.events, labels)
    _finish(a2, "specific force [m/s²]", f.events, False)
    a2.set_xlabel("sim time [s]")
    return fig


def _fig_baro(f: Flight, ax=None, labels=True):
    fig, ax = _ax(ax)
    if _has(f.baro):
        ax.plot(f.baro["t_s"], f.baro["pressure_pa"], lw=0.8, label="static pressure")
    ax.set_title("Barometer")
    _finish(ax, "[Pa]", f.events, labels)
    return fig


def _fig_range(f: Flight, ax=None, labels=True):
    """The rangefinder's readings (slant range from the tail), its no-return readings marked at its maximum range,
    and the CG's height (truth, estimate) while it is within that range."""
    fig, ax = _ax(ax)
    if _has(f.range):
        t, r = f.range["t_s"], f.range["range_m"]
        top = float(np.nanmax(f.range["max_range_m"]))
        ok = np.isfinite(r)
        ax.plot(t[ok], r[ok], ".", ms=2.5, label="range reading")
        far = np.isposinf(r)
        if far.any():
            ax.plot(t[far], np.full(far.sum(), top), "|", color="0.6", ms=4, label="no return (+inf)")
        near = np.isneginf(r)
        if near.any():
            ax.plot(t[near], np.zeros(near.sum()), "|", color="C3", ms=4, label="too close (-inf)")
        for d, style, name in ((f.truth, "-", "truth CG z"), (f.nav, "--", "nav CG z")):
            if _has(d):
                z = d["p_n"][:, 2]
                ax.plot(d["t_s"], np.where(z <= top, z, np.nan), style, lw=0.9, label=name)
        ax.set_ylim(-0.3, top * 1.05)
    ax.set_title("Rangefinder (slant range along the body −z, from the tail)")
    _finish(ax, "[m]", f.events, labels)
    return fig


def _ax(ax):
    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    ax.set_xlabel("sim time [s]")
    return fig, ax


def _fig_summary(f: Flight):
    fig, axes = plt.subplots(2, 3, figsize=(16, 8.5), constrained_layout=True)
    _fig_altitude(f, axes[0, 0])
    _fig_velocity(f, axes[0, 1], labels=False)
    _fig_attitude(f, axes[0, 2], labels=False)
    _fig_gimbal(f, axes[1, 0], labels=False)
    ax = axes[1, 1]
    j = f.actuators.get("joints", {})
    if WHEEL_JOINT in j:
        ax.plot(f.actuators["t_s"], j[WHEEL_JOINT]["velocity"], label="speed [rad/s]")
        ax2 = ax.twinx()
        ax2.plot(f.actuators["t_s"], j[WHEEL_JOINT]["effort"], color="C1", lw=0.8, label="torque [N·m]")
        ax2.set_ylabel("torque [N·m]", color="C1")
    ax.set_title("Reaction wheel")
    _finish(ax, "speed [rad/s]", f.events, False)
    _fig_thrust(f, axes[1, 2], labels=False)
    for a in axes[1]:
        a.set_xlabel("sim time [s]")
    title = f.name
    if _has(f.truth):
        z = f.truth["p_n"][:, 2]
        v_end = f.truth["v_n"][-1]
        tilt_end = np.degrees(attitude_angles(f.truth["q_nb"][-1:])["tilt_rad"][0])
        title += (
            f"   apogee {z.max():.1f} m   end: t={f.truth['t_s'][-1]:.2f} s, z={z[-1]:.2f} m, "
            f"|v|={np.linalg.norm(v_end):.2f} m/s, tilt={tilt_end:.1f} deg"
        )
    fig.suptitle(title, fontsize=11)
    return fig


#: rows of the fault timeline, top to bottom
FAULT_ROWS = ("injected", "sim", "nav", "guidance", "control")
#: detection level -> marker colour (recovered, warn, error)
LEVEL_COLORS = {0: "tab:green", 1: "tab:orange", 2: "tab:red"}


def _fig_faults(f: Flight):
    """What was injected and when each node saw it: the altitude (phases shaded) over a timeline with a row per
    source — the injected faults' windows (/vehicle/events fault_start..fault_end), the sim's lockstep and input
    faults (``fault`` events), and each node's detections (/gnc/events; red error, orange warning, green recovered)."""
    fig, (a1, a2) = plt.subplots(
        2, 1, figsize=(11, 6.5), sharex=True, constrained_layout=True, gridspec_kw={"height_ratios": [1.3, 1]}
    )
    _fig_altitude(f, a1)
    a1.set_xlabel("")
    y = {r: len(FAULT_ROWS) - 1 - i for i, r in enumerate(FAULT_ROWS)}
    t_end = float(f.truth["t_s"][-1]) if _has(f.truth) else None
    open_at: dict[str, float] = {}
    for ev in f.events:
        spec = ev.values.get("fault", ev.message)
        if ev.name == "fault_start":
            open_at[spec] = ev.t_s
        elif ev.name == "fault_end" and spec in open_at:
            a2.plot([open_at.pop(spec), ev.t_s], [y["injected"]] * 2, lw=6, color="tab:purple", solid_capstyle="butt")
        elif ev.name == "fault":
            a2.plot(ev.t_s, y["sim"], "x", color="tab:red", ms=6)
    for t0 in open_at.values():  # to the end of the flight
        a2.plot([t0, t_end if t_end is not None else t0], [y["injected"]] * 2, lw=6, color="tab:purple")
    starts = [ev for ev in f.events if ev.name == "fault_start"]
    for ev in starts[:6]:
        a2.text(ev.t_s, y["injected"] + 0.25, ev.values.get("fault", ev.message), fontsize=7)
    labelled = 0
    for d in f.detections:
        row = y.get(str(d.get("source")))
        if row is None:
            continue
        level = int(d.get("level", 1))
        a2.plot(d["t_s"], row, "o", color=LEVEL_COLORS.get(level, "0.4"), ms=5, gid=f"detection:{d['name']}")
        if labelled < 25 and level > 0:
            a2.text(d["t_s"], row + 0.2, d["name"], fontsize=6.5, rotation=20)
            labelled += 1
    a2.set_yticks(list(y.values()), list(y.keys()))
    a2.set_ylim(-0.6, len(FAULT_ROWS) - 0.2)
    a2.set_title(
        f"Faults: {len(starts)} injected, {sum(ev.name == 'fault' for ev in f.events)} sim fault events, "
        f"{sum(int(d.get('level', 1)) > 0 for d in f.detections)} detections (/gnc/events)"
    )
    a2.set_xlabel("sim time [s]")
    _finish(a2, "", f.events, labels=False, legend=False)
    return fig


def figures(f: Flight) -> dict:
    """Name -> matplotlib Figure for every plot (the caller closes them); ``faults`` only for a flight that had
    one (an injected fault, a sim fault event or a detection)."""
    extra = {}
    if f.detections or any(ev.name in ("fault", "fault_start") for ev in f.events):
        extra["faults"] = _fig_faults(f)
    return {
        **extra,
        "summary": _fig_summary(f),
        "altitude": _fig_altitude(f),
        "velocity": _fig_velocity(f),
        "attitude": _fig_attitude(f),
        "gimbal": _fig_gimbal(f),
        "wheel": _fig_wheel(f),
        "thrust": _fig_thrust(f),
        "imu": _fig_imu(f),
        "baro": _fig_baro(f),
        "range": _fig_range(f),
    }


def plot_bag(bag: str | os.PathLike, out_dir: str | os.PathLike | None = None, dpi: int = 110) -> dict[str, Path]:
    """Write ``<name>.png`` for every figure into ``out_dir`` (default ``<bag>/plots``); returns the paths."""
    out = Path(out_dir) if out_dir is not None else Path(bag) / "plots"
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, fig in figures(load_flight(bag)).items():
        paths[name] = out / f"{name}.png"
        fig.savefig(paths[name], dpi=dpi)
        plt.close(fig)
    return paths
