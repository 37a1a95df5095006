"""The failure-injection matrix (issue 9): every injectable fault × flight phase × seeds, flown in process on the
graph's cores (``scripts/fault_matrix.py``).

Each case is the default mission (trajectory guidance, ``lqr_d_td`` on the RIEKF, the nominal vehicle of
``run_sil.py``) with one fault (:mod:`vtvl_common.faults`) injected at the start of a phase (:data:`PHASES`); a
landing-motor fault is a property of the motor and has one case (phase ``motor``). A case records the verdict
(the flight summary's words: landed / hard / tipped / relifted / crashed / timeout, or ``aborted`` when guidance
ended the flight in ABORT), whether it completed, how many ticks an actuator's state was not finite
(``nan_commands``: a NaN that reached an actuator; every non-finite command is refused at the plant's input, as the
sim node refuses it, and counted as ``refused_commands``), and the detection latency: the first tick after the
fault's start at which the navigation's counters for that sensor (:data:`DETECTORS`) move, the control loop's input
checks (:data:`NODE_DETECTORS`) fire, or the guidance leaves its nominal phases; for a killed node, the first tick it
does not answer. Node faults (``nav``/``guidance``/``control``: ``nan`` for a moment, ``kill``) fly in process too
(:class:`~vtvl_bringup.campaign.runner.ClosedLoop` acts as the nodes do); a ``stall`` is a wall-clock fault and
flies through the graph only (:func:`graph_cases`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from vtvl_common.faults import NODES

__all__ = [
    "PHASES",
    "SENSOR_KINDS",
    "MOTOR_KINDS",
    "DETECTORS",
    "FaultCase",
    "cases",
    "run_case",
    "run_matrix",
    "table",
]

#: phase -> START of a fault injected in it
PHASES = {
    "pad": "1.0",
    "ascent": "liftoff+0.5",
    "coast": "ascent_burnout+0.3",
    "descent": "apogee+0.5",
    "landing_burn": "landing_ignition+0.1",
}
SENSOR_KINDS = ("off", "stuck", "nan", "garbage", "bias", "noise", "delayed", "intermittent")
ACTUATOR_KINDS = (("gimbal", "stuck"), ("gimbal", "offset"), ("wheel", "dead"), ("wheel", "saturated"))
ACTUATOR_KINDS += (("gimbal", "rate"),)
MOTOR_KINDS = ("late", "none", "weak", "early_burnout")
#: node faults of the in-process matrix: NaN for NODE_NAN_S seconds, or killed
NODE_KINDS = (("nan", "+0.5"), ("kill", ""))
#: the control loop's counters that say its inputs went bad (a NaN estimate or setpoint, a lost setpoint)
NODE_DETECTORS = ("nav_invalid", "bad_setpoint", "no_setpoint")
#: sensor -> the navigation counters that say it misbehaves
DETECTORS = {
    "gyro": ("imu_nonfinite", "imu_clipped", "imu_frozen", "imu_gap", "imu_stale", "degraded_ticks"),
    "accel": ("imu_nonfinite", "imu_clipped", "imu_frozen", "imu_gap", "imu_stale", "degraded_ticks"),
    "baro": ("baro_nonfinite", "baro_gated", "baro_forced", "baro_rejected", "baro_frozen"),
    "range": ("range_nonfinite", "range_gated", "range_forced", "range_rejected", "range_frozen"),
    "gnss": ("gnss_nonfinite", "gnss_gated", "gnss_stale", "gnss_frozen"),
}
#: quick mode: each sensor kind once, in the phase where it matters most, plus the motor faults
QUICK_PHASE = {"gyro": "descent", "accel": "descent", "baro": "descent", "range": "landing_burn", "gnss": "descent"}


@dataclass(frozen=True)
class FaultCase:
    """One run of the matrix (picklable)."""

    spec: str
    target: str
    kind: str
    phase: str
    seed: int


def cases(seeds: Sequence[int], quick: bool = False, sensors: Sequence[str] = ("gyro", "accel", "baro", "range")):
    """The matrix's cases: sensor kinds × phases (quick: one phase each), actuator kinds × the airborne phases (quick:
    the landing burn) and the motor kinds, for every seed given."""
    out = []
    for seed in seeds:
        for sensor in sensors:
            phases = [QUICK_PHASE[sensor]] if quick else list(PHASES)
            for kind in SENSOR_KINDS:
                for ph in phases:
                    out.append(FaultCase(f"{sensor}:{kind}@{PHASES[ph]}", sensor, kind, ph, int(seed)))
        for target, kind in ACTUATOR_KINDS:
            for ph in ["landing_burn"] if quick else [p for p in PHASES if p != "pad"]:
                out.append(FaultCase(f"{target}:{kind}@{PHASES[ph]}", target, kind, ph, int(seed)))
        for kind in MOTOR_KINDS:
            out.append(FaultCase(f"landing_motor:{kind}@0", "landing_motor", kind, "motor", int(seed)))
        for node in NODES:
            for kind, dur in NODE_KINDS:
                for ph in ["descent"] if quick else [p for p in PHASES if p != "pad"]:
                    out.append(FaultCase(f"{node}:{kind}@{PHASES[ph]}{dur}", node, kind, ph, int(seed)))
    return out


def graph_cases(seeds: Sequence[int], quick: bool = False) -> list[FaultCase]:
    """The graph-only cases: each node stalled (the default 3 s, beyond the sim's 2 s lockstep timeout) in the
    descent (quick) or in every airborne phase."""
    return [
        FaultCase(f"{node}:stall@{PHASES[ph]}", node, "stall", ph, int(seed))
        for seed in seeds
        for node in NODES
        for ph in (["descent"] if quick else [p for p in PHASES if p != "pad"])
    ]


def _event_times(summary: dict[str, Any]) -> dict[str, float]:
    """First time of each flight event in a flight summary."""
    out: dict[str, float] = {}
    for e in summary.get("events", []):
        out.setdefault(e["name"], float(e["t_s"]))
    return out


def _fault_start(summary: dict[str, Any]) -> float | None:
    for e in summary.get("injected_faults", []):
        if e["name"] == "fault_start":
            return float(e["t_s"])
    return None


#: detection events kept per case in the results (a flickering sensor's episodes are merged, but a case may still
#: have many; ``detections_total`` counts them all)
MAX_DETECTIONS = 20


def _detections(res: dict[str, Any], dets: list[dict[str, Any]], t0: float | None) -> None:
    """The case's detection events (/gnc/events, ``vtvl_common.detections``) and the first one at or after the
    fault's start: who saw it first, and what (``first_detection``, ``first_detection_s`` after the start)."""
    res["detections_total"] = len(dets)
    res["detections"] = dets[:MAX_DETECTIONS]
    first = next((d for d in dets if t0 is not None and float(d["t_s"]) >= t0 - 1e-9), None)
    res["first_detection"] = f"{first['source']} {first['name']}" if first else None
    res["first_detection_s"] = float(first["t_s"]) - t0 if first and t0 is not None else None


def run_case(case: FaultCase) -> dict[str, Any]:
    """Fly one case (module docstring); an exception is a result too (``completed`` false, the error kept)."""
    from vtvl_bringup import paths
    from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process
    from vtvl_bringup.launch import sil

    res: dict[str, Any] = {**case.__dict__, "completed": False}
    try:
        nav, guidance = sil.resolve_defaults(sil.DEFAULT_CONTROLLER, None, None)
        opts = sil.SilOptions(
            seed=case.seed, controller=sil.DEFAULT_CONTROLLER, nav=nav, guidance=guidance, faults=[case.spec]
        )
        prep = sil.prepare(opts)
        cl = ClosedLoop(
            prep.vehicle,
            nav,
            sil.DEFAULT_CONTROLLER,
            config_dir=paths.config_dir(),
            guidance=guidance,
            faults=prep.faults,
        )
        bad_actuator: list[float] = []

        def check(out) -> None:  # a NaN that reached an actuator (what the sim's refusal must prevent)
            a = out.actuators
            vals = [*a.gimbal_rad, a.wheel_speed_rad_s, a.wheel_torque_nm, *np.atleast_1d(a.thrust_n)]
            if not all(math.isfinite(float(x)) for x in vals):
                bad_actuator.append(a.t_s)

        r = run_in_process(prep.vehicle, case.seed, cl, paths.config_dir(), on_tick=check, faults=[case.spec])
    except Exception as exc:  # a case that breaks the stack is a finding, not a crash of the matrix
        res["error"] = f"{type(exc).__name__}: {exc}"
        return res
    s = r.summary
    phases = {g.phase for g in cl.guidance_outputs}
    verdict = s.get("landing") or s.get("end_reason")
    # aborted: guidance ended the flight in ABORT (one it left again — a late motor that lit — is not)
    stayed = bool(cl.guidance_outputs) and cl.guidance_outputs[-1].phase == "ABORT"
    res.update(
        completed=True,
        verdict="aborted" if stayed and verdict != "landed" else verdict,
        guidance_aborted="ABORT" in phases,
        touchdown_speed_m_s=s.get("touchdown_speed_m_s"),
        nan_commands=len(bad_actuator),
        refused_commands=sum(1 for e in s.get("faults", []) if e["values"].get("kind") == "bad_command"),
        nonfinite_nav=sum(
            1 for n in cl.nav_states if not (math.isfinite(float(n.p_n.sum())) and math.isfinite(float(n.q_nb.sum())))
        ),
    )
    if cl.nav_states:  # the navigation's final counters (what it saw), nonzero ones only
        res["nav_counters"] = {k: v for k, v in cl.nav_states[-1].counters.items() if v}
    t0 = _fault_start(s)  # the injection's fault_start (sensors, actuators; the landing motor's at the fire command)
    if case.target in NODES:  # the node acts on its own fault: its start is the spec's, on the flight's events
        t0 = next(iter(cl.node_faults[case.target].specs)).start_time(_event_times(s))
    res["fault_start_t_s"] = t0
    _detections(res, [d.as_dict() for d in cl.detections], t0)
    det = None
    if t0 is not None and case.target in NODES:
        if case.kind == "kill":  # the first tick the node did not answer (the graph's sim times out on it there)
            missed = cl.first_missed_s.get(case.target)
            det = missed - t0 if missed is not None else None
        else:
            before: dict = {}
            for c in cl.commands:
                if c.t_s < t0:
                    before = c.counters
                elif any(c.counters.get(k, 0) > before.get(k, 0) for k in NODE_DETECTORS):
                    det = c.t_s - t0
                    break
            refused = [e["t_s"] for e in s.get("faults", []) if e["values"].get("kind") == "bad_command"]
            if refused and (det is None or refused[0] - t0 < det):
                det = refused[0] - t0
    elif t0 is not None and cl.nav_states:
        keys = DETECTORS.get(case.target, ())
        before = None
        for n in cl.nav_states:
            if n.t_s < t0:
                before = n.counters
                continue
            base = before or {}
            if any(n.counters.get(k, 0) > base.get(k, 0) for k in keys) or n.mode == "degraded":
                det = n.t_s - t0
                break
    if det is None and t0 is not None and "ABORT" in phases:
        det = next((g.t_s - t0 for g in cl.guidance_outputs if g.phase == "ABORT" and g.t_s >= t0), None)
    res["detection_s"] = det
    return res


def run_matrix(
    all_cases: Sequence[FaultCase],
    workers: int | None = None,
    scheduler: str | None = None,
    executor: Executor | None = None,
    case_timeout_s: float = 600.0,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Every case on an executor (a process pool, or Dask with ``scheduler``); ``workers=0`` runs in this process.
    A case not finished ``case_timeout_s`` × (cases / workers) after the start is reported ``hung``."""
    from vtvl_bringup.campaign.nav import run_tasks

    n_workers = workers or os.cpu_count() or 1
    budget = case_timeout_s * max(1.0, len(all_cases) / n_workers)
    kw = {"workers": workers, "scheduler": scheduler, "executor": executor, "timeout_s": budget}
    out = run_tasks(run_case, list(all_cases), **kw, progress=progress, desc="fault matrix", on_timeout="keep")
    return [
        r if r is not None else {**all_cases[i].__dict__, "completed": False, "hung": True} for i, r in enumerate(out)
    ]


def run_graph_case(case: FaultCase, run_dir) -> dict[str, Any]:
    """One case through the node graph (``run_sil.py``'s default mission with ``--fault``): its verdict, and whether
    the bag holds every message the sim published (per topic: the bag's count against the sim's ``published``)."""
    from pathlib import Path

    from vtvl_bringup.launch import sil
    from vtvl_bringup.record import bag as bagmod

    nav, guidance = sil.resolve_defaults(sil.DEFAULT_CONTROLLER, None, None)
    opts = sil.SilOptions(
        seed=case.seed,
        controller=sil.DEFAULT_CONTROLLER,
        nav=nav,
        guidance=guidance,
        faults=[case.spec],
        run_dir=Path(run_dir),
        progress=False,
    )
    rc, s = sil.run(opts)
    res: dict[str, Any] = {**case.__dict__, "graph": True, "completed": rc == 0, "exit_status": rc}
    res["verdict"] = s.get("landing") or s.get("end_reason")
    res["refused_commands"] = sum(1 for e in s.get("faults", []) if e.get("values", {}).get("kind") == "bad_command")
    res["node_faults"] = s.get("node_faults", [])
    res["killed_nodes"] = s.get("killed_nodes", {})
    missing: dict[str, tuple[int, int]] = {}
    res["nan_commands"] = 0
    if s.get("bag"):
        spans = bagmod.phase_spans(s["bag"])
        if res["verdict"] != "landed" and spans and spans[-1][2] == "ABORT":  # ended in ABORT, as in process
            res["verdict"] = "aborted"
        res["nan_commands"] = nonfinite_actuator_ticks(s["bag"])
        counts = bagmod.message_counts(s["bag"])
        missing = {t: (counts.get(t, 0), n) for t, n in s.get("published", {}).items() if counts.get(t, 0) != n}
    if isinstance(s.get("detections"), list):
        t0 = _fault_start(s)
        if case.target in NODES:  # the node acts on its own fault: its start is the spec's, on the flight's events
            from vtvl_common.faults import parse_fault

            t0 = parse_fault(case.spec).start_time(_event_times(s))
        _detections(res, s["detections"], t0)
    res["bag_incomplete"] = bool(missing) or not s.get("bag")
    res["bag_missing"] = {t: f"{a} of {b}" for t, (a, b) in missing.items()}
    return res


def nonfinite_actuator_ticks(bag) -> int:
    """How many /truth/actuators messages of a bag hold a non-finite value in a field the joint uses (gimbal
    deflections, wheel speed and torque, thrusts; the message's other fields are NaN by convention): a NaN that
    reached an actuator."""
    from vtvl_bringup.record import bag as bagmod
    from vtvl_common.ros.conversions import ACTUATOR_JOINTS

    j = bagmod.joint_state_arrays(bag)["joints"]
    gx, gy, wheel, ascent, landing = (j[n] for n in ACTUATOR_JOINTS)
    used = [gx["position"], gy["position"], wheel["velocity"], wheel["effort"], ascent["effort"], landing["effort"]]
    return int((~np.all(np.isfinite(np.vstack(used)), axis=0)).sum())


def summary(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """``{"cases", "completed", "hung", "nan_commands", "bag_incomplete", "landed"}`` (issue 9); ``bag_incomplete``
    counts the graph cases whose bag lacks a message the sim published (in-process cases record no bag)."""
    return {
        "cases": len(results),
        "completed": sum(bool(r.get("completed")) for r in results),
        "hung": sum(bool(r.get("hung")) for r in results),
        "nan_commands": sum(int(r.get("nan_commands") or 0) for r in results),
        "bag_incomplete": sum(bool(r.get("bag_incomplete")) for r in results),
        "landed": sum(r.get("verdict") == "landed" for r in results),
    }


def table(results: Sequence[dict[str, Any]]) -> str:
    """Markdown: a row per fault, a column per phase; each cell the verdicts over the seeds and the median
    detection latency; the last column the detection event (/gnc/events) most often seen first after the fault's
    start, over the row's cases."""
    cols = [*PHASES, "motor"]
    rows: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for r in results:
        label = f"{r['target']}:{r['kind']}" + (" (graph)" if r.get("graph") else "")
        rows.setdefault(label, {}).setdefault(r["phase"], []).append(r)
    used = [c for c in cols if any(c in v for v in rows.values())]
    lines = ["| fault | " + " | ".join(used) + " | first detection |", "|---|" + "---|" * (len(used) + 1)]
    for name, by in rows.items():
        cells = []
        for c in used:
            rs = by.get(c, [])
            if not rs:
                cells.append("")
                continue
            counts: dict[str, int] = {}
            for r in rs:
                v = r.get("verdict") if r.get("completed") else ("hung" if r.get("hung") else "error")
                counts[str(v)] = counts.get(str(v), 0) + 1
            txt = ", ".join(f"{n} {v}" for v, n in sorted(counts.items(), key=lambda kv: -kv[1]))
            dets = sorted(r["detection_s"] for r in rs if r.get("detection_s") is not None)
            if any(r.get("graph") for r in rs):
                txt += " (bag incomplete)" if any(r.get("bag_incomplete") for r in rs) else " (bag whole)"
            else:
                txt += f" (det {dets[len(dets) // 2]:.2f} s)" if dets else " (undetected)"
            cells.append(txt)
        firsts: dict[str, int] = {}
        for rs in by.values():
            for r in rs:
                if r.get("first_detection"):
                    firsts[r["first_detection"]] = firsts.get(r["first_detection"], 0) + 1
        first = max(firsts, key=lambda k: firsts[k]) if firsts else ""
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {first} |")
    return "\n".join(lines)
