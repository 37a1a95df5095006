"""Replay evaluation of a navigation filter on a recorded bag (ROS-free; ``scripts/evaluate_nav.py``).

A recorded flight holds everything a navigation node consumed: /clock, /imu, /baro, /vehicle/events and,
with the sensors carried, /range and /gnss/fix + /gnss/vel. :func:`replay_ticks` feeds them, in the recorded
order, through
the same :class:`vtvl_nav.ticks.TickAssembler` the node uses, with the node's order of operations
(``vtvl_nav/nodes/common.py``): ``/clock`` announces a tick, samples are added with their integer-ns stamps,
GNSS fix and velocity are joined by stamp (:class:`vtvl_common.lockstep.ExactSync`) and converted with
:func:`vtvl_nav.gnss.gnss_sample`, a ``touchdown``/``timeout`` event calls ``end_at``, and every complete
tick is released in order. The Navigator therefore receives exactly the Tick objects the node built, and a
filter replayed on a bag of a ``--nav riekf`` run reproduces the recorded /nav/odom bit for bit (a tick the
node released by its wall-clock watchdog is the one exception: a replay never forces a tick).

The estimates are compared with /truth/odom (twist rotated into n by
:func:`vtvl_bringup.record.bag.odometry_arrays`) with :mod:`vtvl_nav.evaluation`: errors, NEES over (p, v, θ),
metrics over the flight phase (liftoff to touchdown, from /vehicle/events) and over the pad phase.

NavConfig: the run folder's own ``params.yaml`` (section ``vtvl_nav``; the folder holding the bag, or the bag
folder itself) when present — the parameters the node ran with — else
:func:`vtvl_bringup.launch.nav_tuning.nav_config` of the default vehicle.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from vtvl_bringup.record import bag as bagmod
from vtvl_common.lockstep import ExactSync
from vtvl_common.params import from_flat, load_params_file
from vtvl_common.verdict import END_EVENT
from vtvl_nav.config import NavConfig
from vtvl_nav.evaluation import (
    DEG,
    METRIC_LABELS,
    Errors,
    chi2_bounds,
    compute_errors,
    flight_window,
    phase_masks,
    quat_conj,
    quat_log,
    quat_mul,
    run_metrics,
)
from vtvl_nav.gnss import gnss_sample
from vtvl_nav.interface import FilterCore, NavState, Tick
from vtvl_nav.registry import FILTERS, make_core
from vtvl_nav.ticks import TickAssembler

__all__ = [
    "FILTERS",
    "END_EVENTS",
    "BagEvaluation",
    "FilterEvaluation",
    "make_core",
    "bag_nav_config",
    "replay_ticks",
    "run_navigator",
    "replay_estimates",
    "recorded_estimates",
    "recorded_filter_name",
    "compare_with_recorded",
    "evaluate_bag",
    "metrics_table",
    "plot_evaluation",
]

END_EVENTS = (END_EVENT,)  # as the node (vtvl_nav.nodes.common)
INPUT_TOPICS = ("/clock", "/imu", "/baro", "/range", "/gnss/fix", "/gnss/vel", "/vehicle/events")


# -- configuration --------------------------------------------------------------------------------------------
def _params_file(bag: str | os.PathLike) -> Path | None:
    b = Path(bag)
    b = b.parent if b.is_file() else b
    for cand in (b.parent / "params.yaml", b / "params.yaml"):
        if cand.is_file():
            return cand
    return None


def bag_has_gnss(bag: str | os.PathLike) -> bool:
    """True if the bag carries both GNSS topics with messages."""
    counts = bagmod.read_info(bag).counts
    return counts.get("/gnss/fix", 0) > 0 and counts.get("/gnss/vel", 0) > 0


def bag_nav_config(bag: str | os.PathLike, gnss: bool | None = None) -> tuple[NavConfig, str]:
    """``(NavConfig, source)`` for replaying ``bag``.

    From ``params.yaml`` next to the bag (section ``vtvl_nav``) if present, else from the default vehicle.
    ``gnss`` overrides ``gnss.enabled``; with ``None`` it is turned off when the bag has no GNSS messages (a
    filter waiting for fixes that were never recorded would never complete a tick). ``range.enabled`` is turned
    off, for the same reason, when the bag has no /range messages.
    """
    pf = _params_file(bag)
    if pf is not None:
        flat = load_params_file(pf, "vtvl_nav")
        # the node's injected faults (docs/faults.md) are a parameter of the node, not of the filter: the replay
        # evaluates the filter (a nav:nan fault's NaN outputs are the node's, and are not replayed)
        flat.pop("faults", None)
        cfg = from_flat(NavConfig, flat, source=str(pf)) if flat else None
    else:
        cfg = None
    if cfg is None:
        from vtvl_bringup.launch.nav_tuning import nav_config
        from vtvl_common.vehicle.config import VehicleConfig

        cfg, source = nav_config(VehicleConfig()), "default vehicle (nav_tuning.nav_config)"
    else:
        source = str(pf)
    has = bag_has_gnss(bag)
    if gnss is None:
        gnss = cfg.gnss.enabled and has
    if gnss and not has:
        raise ValueError(f"{bag}: GNSS requested but the bag has no /gnss/fix + /gnss/vel messages")
    if gnss != cfg.gnss.enabled:
        cfg = replace(cfg, gnss=replace(cfg.gnss, enabled=bool(gnss)))
        source += f" (gnss.enabled -> {bool(gnss)})"
    if cfg.range.enabled and bagmod.read_info(bag).counts.get("/range", 0) == 0:
        cfg = replace(cfg, range=replace(cfg.range, enabled=False))
        source += " (range.enabled -> False: no /range in the bag)"
    return cfg, source


# -- replay ---------------------------------------------------------------------------------------------------
def _ns(t) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def replay_ticks(bag: str | os.PathLike, cfg: NavConfig) -> Iterator[Tick]:
    """The Ticks the navigation node builds from this bag, in order (see the module docstring)."""
    ts = bagmod.typestore()
    asm = TickAssembler(cfg)
    site = cfg.site

    def on_gnss(t_ns: int, parts: dict) -> None:  # = NavNode.on_gnss with cv.gnss_fix_fields/gnss_vel_fields
        fix, vel = parts["fix"], parts["vel"]
        lat, lon, alt = float(np.radians(fix.latitude)), float(np.radians(fix.longitude)), fix.altitude
        p_cov = np.array(fix.position_covariance, dtype=float).reshape(3, 3)
        lin = vel.twist.twist.linear
        v_n = np.array([lin.x, lin.y, lin.z])
        v_cov = np.array(vel.twist.covariance, dtype=float).reshape(6, 6)[:3, :3]
        asm.add_gnss(t_ns, gnss_sample(t_ns, lat, lon, alt, p_cov, v_n, v_cov, site))

    sync = ExactSync(["fix", "vel"], on_gnss) if cfg.gnss.enabled else None
    topics = [t for t in INPUT_TOPICS if cfg.gnss.enabled or not t.startswith("/gnss")]
    topics = [t for t in topics if cfg.range.enabled or t != "/range"]
    for m in bagmod.iter_raw(bag, topics):
        msg = ts.deserialize_cdr(m.data, m.msgtype)
        if m.topic == "/clock":
            asm.announce(_ns(msg.clock))
        elif m.topic == "/imu":
            g, a = msg.angular_velocity, msg.linear_acceleration
            asm.add_imu(_ns(msg.header.stamp), np.array([g.x, g.y, g.z]), np.array([a.x, a.y, a.z]))
        elif m.topic == "/baro":
            asm.add_baro(_ns(msg.header.stamp), float(msg.fluid_pressure))
        elif m.topic == "/range":
            asm.add_range(_ns(msg.header.stamp), float(msg.range))
        elif m.topic == "/gnss/fix":
            sync.add("fix", _ns(msg.header.stamp), msg)
        elif m.topic == "/gnss/vel":
            sync.add("vel", _ns(msg.header.stamp), msg)
        elif m.topic == "/vehicle/events":
            t_ns = _ns(msg.header.stamp)
            for st in msg.status:
                if st.name in END_EVENTS:
                    asm.end_at(t_ns)
        yield from asm.ready()


def _stack(states: list[NavState]) -> dict[str, Any]:
    if not states:
        z3 = np.zeros((0, 3))
        return {"t_s": np.zeros(0), "p_n": z3, "v_n": z3, "q_nb": np.zeros((0, 4)), "P": np.zeros((0, 15, 15)),
                "omega_b": z3, "accel_bias_b": z3, "gyro_bias_b": z3, "mode": [], "counters": {}}  # fmt: skip
    return {
        "t_s": np.array([s.t_s for s in states], dtype=float),
        "p_n": np.array([s.p_n for s in states], dtype=float),
        "v_n": np.array([s.v_n for s in states], dtype=float),
        "q_nb": np.array([s.q_nb for s in states], dtype=float),
        "P": np.array([s.P for s in states], dtype=float),
        "omega_b": np.array([s.omega_b for s in states], dtype=float),
        "accel_bias_b": np.array([s.accel_bias_b for s in states], dtype=float),
        "gyro_bias_b": np.array([s.gyro_bias_b for s in states], dtype=float),
        "mode": [s.mode for s in states],
        "counters": dict(states[-1].counters),
    }


def run_navigator(
    ticks: Iterator[Tick] | Sequence[Tick],
    cfg: NavConfig,
    filter_name: str = "riekf",
    core_factory: Callable[[NavConfig], FilterCore] | None = None,
) -> dict[str, Any]:
    """Run ``Navigator(cfg, core).step`` over ``ticks``; the NavStates stacked as arrays.

    See :func:`replay_estimates` for the keys.
    """
    from vtvl_nav.navigator import Navigator

    core = core_factory(cfg) if core_factory is not None else make_core(filter_name, cfg)
    nav = Navigator(cfg, core)
    return _stack([nav.step(t) for t in ticks])


def replay_estimates(
    bag: str | os.PathLike,
    filter_name: str = "riekf",
    cfg: NavConfig | None = None,
    gnss: bool | None = None,
    core_factory: Callable[[NavConfig], FilterCore] | None = None,
) -> dict[str, Any]:
    """Re-run a filter on a bag exactly as the node would.

    Returns
    -------
    dict
        ``t_s (N,)`` tick stamps s, ``p_n (N,3)`` m, ``v_n (N,3)`` m/s (n), ``q_nb (N,4)`` [w,x,y,z],
        ``P (N,15,15)`` (ERR coordinates), ``omega_b``, ``accel_bias_b``, ``gyro_bias_b`` (N,3), ``mode``
        (list of str), ``counters`` (of the last tick), ``cfg`` (the NavConfig used), ``cfg_source``.
    """
    source = "given"
    if cfg is None:
        cfg, source = bag_nav_config(bag, gnss)
    out = run_navigator(replay_ticks(bag, cfg), cfg, filter_name, core_factory)
    out["cfg"], out["cfg_source"] = cfg, source
    return out


def recorded_estimates(bag: str | os.PathLike, topic: str = "/nav/odom") -> dict[str, np.ndarray]:
    """The bag's recorded estimates (:func:`vtvl_bringup.record.bag.odometry_arrays`: ``t_s``, ``p_n``, ``v_n`` in n,
    ``q_nb``, ``omega_b``, ``pose_cov``, ``twist_cov``); empty arrays when the topic is absent."""
    if topic not in bagmod.read_info(bag).topics:
        return {"t_s": np.zeros(0), "p_n": np.zeros((0, 3)), "v_n": np.zeros((0, 3)), "q_nb": np.zeros((0, 4))}
    return bagmod.odometry_arrays(bag, topic)


def recorded_filter_name(bag: str | os.PathLike) -> str | None:
    """The filter that produced the recorded /nav/odom, from /nav/status (``nav/<filter>``), if recorded."""
    if "/nav/status" not in bagmod.read_info(bag).topics:
        return None
    for _t, m in bagmod.decode_topic(bag, "/nav/status"):
        for st in m.status:
            if st.name.startswith("nav/"):
                return st.name[4:]
    return None


def compare_with_recorded(est: dict[str, Any], rec: dict[str, np.ndarray]) -> dict[str, float]:
    """Largest differences between replayed and recorded estimates at common stamps (0 when bit-identical).

    ``v_n`` went through base_link and back (R^T v, then R v): expect ~1e-15, not 0. ``pose_cov`` is
    compared with the (p, θ) blocks of P.
    """
    from vtvl_nav.evaluation import common_indices

    ie, ir = common_indices(est["t_s"], rec["t_s"])
    out = {
        "n_common": len(ie),
        "n_replayed": len(est["t_s"]),
        "n_recorded": len(rec["t_s"]),
    }
    if not len(ie):
        return out
    out["max_dp_m"] = float(np.max(np.abs(est["p_n"][ie] - rec["p_n"][ir])))
    out["max_dq"] = float(np.max(np.abs(est["q_nb"][ie] - rec["q_nb"][ir])))
    out["max_dv_m_s"] = float(np.max(np.abs(est["v_n"][ie] - rec["v_n"][ir])))
    out["max_dtheta_rad"] = float(
        np.max(np.linalg.norm(quat_log(quat_mul(rec["q_nb"][ir], quat_conj(est["q_nb"][ie]))), axis=1))
    )
    if "pose_cov" in rec and "P" in est and len(est["P"]):
        idx = np.r_[0:3, 6:9]
        P6 = est["P"][ie][:, idx[:, None], idx[None, :]]
        out["max_dpose_cov"] = float(np.max(np.abs(P6 - rec["pose_cov"][ir])))
    return out


# -- evaluation -----------------------------------------------------------------------------------------------
@dataclass
class FilterEvaluation:
    """One filter replayed on one bag."""

    name: str
    est: dict[str, Any]
    errors: Errors
    flight: dict[str, float]
    pad: dict[str, float]
    recorded: dict[str, float] | None = None  # compare_with_recorded, if this filter made the bag's /nav/odom


@dataclass
class BagEvaluation:
    """Everything :func:`evaluate_bag` found."""

    bag: Path
    cfg: NavConfig
    cfg_source: str
    window: tuple[float, float]
    events: list[bagmod.Event]
    filters: dict[str, FilterEvaluation] = field(default_factory=dict)
    recorded_filter: str | None = None
    recorded: dict[str, float] | None = None  # metrics of the recorded /nav/odom (no P: no NEES)


def _truth(bag) -> dict[str, np.ndarray]:
    if "/truth/odom" not in bagmod.read_info(bag).topics:
        raise ValueError(f"{bag}: no /truth/odom recorded, nothing to compare with")
    return bagmod.odometry_arrays(bag, "/truth/odom")


def evaluate_bag(
    bag: str | os.PathLike,
    filters: Sequence[str] = ("riekf",),
    gnss: bool | None = None,
    cfg: NavConfig | None = None,
) -> BagEvaluation:
    """Replay each filter on ``bag`` and compare it with /truth/odom (and with the recorded /nav/odom)."""
    bag = Path(bag)
    source = "given"
    if cfg is None:
        cfg, source = bag_nav_config(bag, gnss)
    truth = _truth(bag)
    evs = bagmod.events(bag) if "/vehicle/events" in bagmod.read_info(bag).topics else []
    window = flight_window(truth, evs)
    res = BagEvaluation(bag, cfg, source, window, evs, recorded_filter=recorded_filter_name(bag))
    rec = recorded_estimates(bag)
    for name in filters:
        est = replay_estimates(bag, name, cfg=cfg)
        err = compute_errors(est, truth)
        masks = phase_masks(err.t_s, window)
        fe = FilterEvaluation(name, est, err, run_metrics(err, masks["flight"]), run_metrics(err, masks["pad"]))
        if len(rec["t_s"]) and (res.recorded_filter in (None, name)):
            fe.recorded = compare_with_recorded(est, rec)
        res.filters[name] = fe
    if len(rec["t_s"]):
        err = compute_errors(rec, truth)
        res.recorded = run_metrics(err, phase_masks(err.t_s, window)["flight"])
    return res


_TABLE_KEYS = (
    "att_rms_deg", "att_max_deg", "tilt_rms_deg", "heading_rms_deg", "pos_vert_rms_m", "vel_vert_rms_m_s",
    "pos_horiz_rms_m", "vel_horiz_rms_m_s", "pos_max_m", "vel_max_m_s",
)  # fmt: skip


def _fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def metrics_table(res: BagEvaluation) -> str:
    """Markdown table: one column per filter (flight phase; NEES also on the pad), plus the comparison with
    the recorded /nav/odom."""
    names = list(res.filters)
    head = "| metric (flight phase) | " + " | ".join(names) + " |"
    lines = [
        f"Bag `{res.bag}` — NavConfig from {res.cfg_source}; GNSS {'on' if res.cfg.gnss.enabled else 'off'}; "
        f"flight {res.window[0]:.3f} s – {res.window[1]:.3f} s",
        "",
        head,
        "|---|" + "---:|" * len(names),
    ]
    for k in _TABLE_KEYS:
        label, unit = METRIC_LABELS[k]
        lines.append(f"| {label} [{unit}] | " + " | ".join(_fmt(res.filters[n].flight[k]) for n in names) + " |")
    for c in "enu":
        lines.append(
            f"| position RMS {c.upper()} / max [m] | "
            + " | ".join(
                f"{_fmt(res.filters[n].flight[f'pos_rms_m_{c}'])} / {_fmt(res.filters[n].flight[f'pos_max_m_{c}'])}"
                for n in names
            )
            + " |"
        )
    for c in "enu":
        lines.append(
            f"| velocity RMS {c.upper()} / max [m/s] | "
            + " | ".join(
                f"{_fmt(res.filters[n].flight[f'vel_rms_m_s_{c}'])} / {_fmt(res.filters[n].flight[f'vel_max_m_s_{c}'])}"
                for n in names
            )
            + " |"
        )
    for phase in ("flight", "pad"):
        row = []
        for n in names:
            m = getattr(res.filters[n], phase)
            row.append(f"{_fmt(m['nees_mean'])} [{_fmt(m['nees_mean_lo'])}, {_fmt(m['nees_mean_hi'])}]; "
                       f"{100 * m['nees_in_bounds']:.0f} % of ticks in [{m['nees_lo']:.2f}, {m['nees_hi']:.2f}]"
                       if not math.isnan(m["nees_mean"]) else "n/a")  # fmt: skip
        lines.append(f"| mean NEES, {phase} [χ² 95 % of the mean]; ticks inside χ²(9) 95 % | " + " | ".join(row) + " |")
    lines.append(
        "| ticks (flight / pad) | "
        + " | ".join(f"{res.filters[n].flight['n_ticks']} / {res.filters[n].pad['n_ticks']}" for n in names)
        + " |"
    )
    for n in names:
        r = res.filters[n].recorded
        if r is not None:
            extra = "".join(
                f", {k} {r[k]:.3g}" for k in ("max_dp_m", "max_dq", "max_dv_m_s", "max_dpose_cov") if k in r
            )
            lines.append("")
            lines.append(
                f"Replayed `{n}` vs recorded /nav/odom ({res.recorded_filter or 'filter unknown'}): "
                f"{r['n_common']} common ticks of {r['n_replayed']} replayed / {r['n_recorded']} recorded{extra}"
            )
    return "\n".join(lines)


# -- plots ----------------------------------------------------------------------------------------------------
def _bag_label(bag: Path) -> str:
    return f"{bag.parent.name}/{bag.name}" if bag.name == "bag" else bag.name


def plot_evaluation(res: BagEvaluation, out_dir: str | os.PathLike, dpi: int = 110) -> dict[str, Path]:
    """PNGs: per filter ``errors_<f>.png`` (p, v, θ errors per axis with ±3σ from P) and ``nees_<f>.png``
    (NEES with the χ²(9) 95 % band), and ``attitude_error.png`` comparing the filters; events marked."""
    import matplotlib.pyplot as plt

    from vtvl_bringup.report.plot import _mark_events

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    evs = res.events
    for name, fe in res.filters.items():
        e = fe.errors
        fig, axes = plt.subplots(3, 3, sharex=True, figsize=(15, 9), constrained_layout=True)
        rows = [("position", e.dp_n, e.sigma[:, 0:3], 1.0, "m"), ("velocity", e.dv_n, e.sigma[:, 3:6], 1.0, "m/s"),
                ("attitude", e.dth_n, e.sigma[:, 6:9], DEG, "deg")]  # fmt: skip
        for r, (label, val, sig, scale, unit) in enumerate(rows):
            for c, axis in enumerate("ENU"):
                ax = axes[r, c]
                ax.fill_between(
                    e.t_s, -3 * sig[:, c] * scale, 3 * sig[:, c] * scale, color="C0", alpha=0.2, lw=0, label="±3σ (P)"
                )
                ax.plot(e.t_s, val[:, c] * scale, "C3", lw=0.8, label="error")
                ax.set_title(f"{label} error {axis}" + (" (about)" if label == "attitude" else ""), fontsize=9)
                ax.set_ylabel(f"[{unit}]")
                fl = e.t_s > res.window[0]  # scale to the flight: the alignment prior would flatten it
                if fl.any():
                    lim = 1.15 * scale * float(np.nanmax(np.r_[np.abs(val[fl, c]), 3 * sig[fl, c], 1e-12]))
                    ax.set_ylim(-lim, lim)
                ax.grid(True, alpha=0.3)
                _mark_events(ax, evs, labels=(r == 0 and c == 0))
                if r == 0 and c == 0:
                    ax.legend(fontsize=7, loc="best")
        for ax in axes[2]:
            ax.set_xlabel("sim time [s]")
        m = fe.flight
        fig.suptitle(
            f"{name} on {_bag_label(res.bag)}: attitude RMS {m['att_rms_deg']:.3f}° (max {m['att_max_deg']:.3f}°), "
            f"vertical p/v RMS {m['pos_vert_rms_m']:.3f} m / {m['vel_vert_rms_m_s']:.3f} m/s (flight phase)",
            fontsize=11,
        )
        paths[f"errors_{name}"] = out / f"errors_{name}.png"
        fig.savefig(paths[f"errors_{name}"], dpi=dpi)
        plt.close(fig)

        fig, ax = plt.subplots(figsize=(10, 4.5), constrained_layout=True)
        lo, hi = chi2_bounds(9, 1)
        ax.axhspan(lo, hi, color="C2", alpha=0.15, label=f"χ²(9) 95 % [{lo:.2f}, {hi:.2f}]")
        ax.axhline(9.0, color="C2", lw=0.8)
        ax.semilogy(e.t_s, np.where(np.isfinite(e.nees) & (e.nees > 0), e.nees, np.nan), "C0", lw=0.8, label="NEES")
        ax.set_title(f"{name}: NEES over (p, v, θ) — mean {fe.flight['nees_mean']:.2f} in flight")
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel("NEES [-]")
        ax.grid(True, which="both", alpha=0.3)
        _mark_events(ax, evs)
        ax.legend(fontsize=7, loc="best")
        paths[f"nees_{name}"] = out / f"nees_{name}.png"
        fig.savefig(paths[f"nees_{name}"], dpi=dpi)
        plt.close(fig)
    if res.filters:
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(10, 6.5), constrained_layout=True)
        for i, (name, fe) in enumerate(res.filters.items()):
            a1.plot(fe.errors.t_s, fe.errors.tilt_deg, f"C{i}", lw=0.9, label=f"{name} tilt")
            a2.plot(fe.errors.t_s, fe.errors.heading_deg, f"C{i}", lw=0.9, label=f"{name} heading")
        a1.set_title("Attitude error: tilt |δθ_EN| and heading δθ_U")
        a1.set_ylabel("tilt [deg]")
        a2.set_ylabel("heading [deg]")
        a2.set_xlabel("sim time [s]")
        for ax, lab in ((a1, True), (a2, False)):
            ax.grid(True, alpha=0.3)
            _mark_events(ax, evs, labels=lab)
            ax.legend(fontsize=7, loc="best")
        paths["attitude_error"] = out / "attitude_error.png"
        fig.savefig(paths["attitude_error"], dpi=dpi)
        plt.close(fig)
    return paths
