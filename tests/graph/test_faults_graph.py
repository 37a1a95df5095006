"""Injected faults through the graph (issue 9): a malformed spec is refused before anything starts (exit 2, named),
and a sensor fault in the graph records exactly the samples the in-process runner makes for the same seed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vtvl_bringup.campaign.runner import run_in_process
from vtvl_bringup.launch import sil
from vtvl_bringup.record import bag as bagmod

ROOT = Path(__file__).resolve().parents[2]


def test_a_malformed_fault_is_refused_before_anything_starts(tmp_path):
    for args, words in [
        (["--fault", "baro:melt@1"], "baro has no fault 'melt'"),
        (["--fault", "guidance:kill@1+2"], "a killed node does not come back"),
    ]:
        p = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "run_sil.py"), *args, "--run-dir", str(tmp_path / "x")],
            capture_output=True,
            text=True,
            timeout=120,
            env={"VTVL_IN_VENV": "1", "PATH": "/usr/bin:/bin"},
        )
        assert p.returncode == 2, p.stderr
        assert words in p.stderr and args[1] in p.stderr
        assert not (tmp_path / "x").exists()  # nothing started, nothing written
    cfg = tmp_path / "run.yaml"
    cfg.write_text("faults:\n  - baro:stuck@apogee+0.5\n  - range:off@moonrise\n")
    rc, s = sil.run(sil.SilOptions(config_files=[cfg], run_dir=tmp_path / "y", progress=False))
    assert rc == sil.EXIT_CONFIG and str(cfg) in s["error"] and "unknown event 'moonrise'" in s["error"]


def test_a_sensor_fault_in_the_graph_equals_the_in_process_one(tmp_path):
    faults = ["baro:stuck@0.5+0.5", "gyro.z:bias=0.05@0.8"]
    over = {"integration.max_time_s": 2.0}
    rc, s = sil.run(sil.SilOptions(seed=4, overrides=over, faults=faults, run_dir=tmp_path / "g", progress=False))
    assert rc == 0, sil.format_summary(s)
    starts = [f["values"]["fault"] for f in s["injected_faults"] if f["name"] == "fault_start"]
    assert starts == faults
    bag = s["bag"]
    prep = sil.prepare(sil.SilOptions(seed=4, overrides=over))
    res = run_in_process(prep.vehicle, 4, None, keep_outputs=True, faults=faults)
    baro = bagmod.fluid_pressure_arrays(bag)
    ref = [x for o in res.outputs for x in o.baro]
    np.testing.assert_array_equal(baro["pressure_pa"], [x.pressure_pa for x in ref])
    stuck = baro["pressure_pa"][(baro["t_s"] >= 0.5) & (baro["t_s"] < 1.0)]
    assert stuck.size > 10 and np.all(stuck == stuck[0])
    imu = bagmod.imu_arrays(bag)
    np.testing.assert_array_equal(imu["gyro_rad_s"], [x.gyro_rad_s for o in res.outputs for x in o.imu])
    names = [e.name for e in bagmod.events(bag)]
    assert names.count("fault_start") == 2 and names.count("fault_end") == 1


def test_a_matrix_case_through_the_graph_keeps_every_published_message(tmp_path):
    from vtvl_bringup.campaign import faults as M

    r = M.run_graph_case(M.FaultCase("baro:stuck@apogee+0.5", "baro", "stuck", "descent", 0), tmp_path / "g")
    assert r["completed"] and r["exit_status"] == 0 and r["nan_commands"] == 0
    assert r["bag_incomplete"] is False and r["bag_missing"] == {}
    assert r["verdict"] == "landed"  # the navigation drops the frozen barometer (docs/faults.md)


def _in_process(seed, faults, **over):
    from vtvl_bringup import paths
    from vtvl_bringup.campaign.runner import ClosedLoop

    opts = sil.SilOptions(seed=seed, controller="lqr_d_td", nav="riekf", guidance="trajectory", faults=faults, **over)
    prep = sil.prepare(opts)
    cl = ClosedLoop(prep.vehicle, "riekf", "lqr_d_td", config_dir=paths.config_dir(), guidance="trajectory",
                    faults=prep.faults)  # fmt: skip
    return cl, run_in_process(prep.vehicle, seed, cl, paths.config_dir(), faults=faults)


def _detections(summary, cl):
    """The graph's /gnc/events (the summary's detections) and the in-process runner's, as comparable rows."""
    graph = [(d["source"], d["name"], round(d["t_s"], 6), d.get("count"), d.get("from")) for d in summary["detections"]]
    ref = [(d.source, d.name, round(d.t_s, 6), d.values.get("count"), d.values.get("from")) for d in cl.detections]
    ref = [(a, b, t, None if c is None else str(c), f) for a, b, t, c, f in ref]
    return sorted(graph, key=str), sorted(ref, key=str)


def _mission(tmp_path, faults, **over):
    opts = sil.SilOptions(
        seed=0, controller="lqr_d_td", nav="riekf", guidance="trajectory", faults=faults, run_dir=tmp_path,
        progress=False, **over,
    )  # fmt: skip
    return sil.run(opts)


def test_nodes_publishing_nan_in_the_graph_equal_the_in_process_run(tmp_path):
    """nav and control injected to publish NaN: the sim refuses every NaN command (a fault event each, the safe command
    applied), no actuator ever holds a NaN, and the flight is the in-process one bit for bit (a NaN node fault is
    deterministic: it acts at the sim time of the ticks the node answers)."""
    from vtvl_bringup.campaign import faults as M

    faults = ["nav:nan@apogee+0.5+0.3", "control:nan@landing_ignition+0.5+0.1"]
    rc, s = _mission(tmp_path / "g", faults)
    assert rc == 0, sil.format_summary(s)
    assert s["node_faults"] == faults
    refused = [f for f in s["faults"] if f["values"].get("kind") == "bad_command"]
    assert len(refused) == 5  # 0.1 s of 20 ms ticks
    assert M.nonfinite_actuator_ticks(s["bag"]) == 0
    odo = bagmod.odometry_arrays(s["bag"], "/nav/odom")
    assert np.isnan(odo["p_n"][:, 2]).sum() == 15  # 0.3 s of ticks
    cl, res = _in_process(0, faults)
    truth = bagmod.odometry_arrays(s["bag"])
    np.testing.assert_array_equal(truth["p_n"], res.p_n)
    np.testing.assert_array_equal(truth["q_nb"], res.q_nb)
    assert sum(c.status == "nav_invalid" for c in cl.commands) == 15
    # the control node's detections: its estimate went bad at the fault's first tick and recovered 0.3 s later
    graph, ref = _detections(s, cl)
    assert graph == ref
    t_apogee = next(e["t_s"] for e in s["events"] if e["name"] == "apogee")
    bad = [d for d in s["detections"] if d["source"] == "control" and d["name"] == "nav_invalid"]
    assert len(bad) == 1 and bad[0]["t_s"] == pytest.approx(t_apogee + 0.5, abs=0.021) and bad[0]["level"] == 2
    back = [d for d in s["detections"] if d["source"] == "control" and d["name"] == "recovered"]
    assert [float(d["lasted_s"]) for d in back] == [pytest.approx(0.3, abs=1e-6)]


def test_a_killed_guidance_node_leaves_the_run_to_finish_without_it(tmp_path):
    """guidance SIGKILLed in the landing burn: the run completes (the launcher expects that death), the sim records the
    lost /guidance/motor, the control node flies upright without setpoint, the bag is whole, and the flight is the
    in-process one bit for bit (the timeouts are wall clock, the kill's tick is not)."""
    from vtvl_bringup.campaign import faults as M

    faults = ["guidance:kill@landing_ignition+0.1"]
    # a longer lockstep timeout: the control gives the setpoint up at 75 % of it, well before the sim gives up
    rc, s = _mission(tmp_path / "g", faults, lockstep_timeout_s=4.0)
    assert rc == 0, sil.format_summary(s)
    assert s["killed_nodes"] == {"guidance": -9}
    lost = [f for f in s["faults"] if f["values"].get("kind") == "lockstep_timeout"]
    assert [f["values"]["topic"] for f in lost] == ["/guidance/motor"]
    counts = bagmod.message_counts(s["bag"])
    assert all(counts.get(t, 0) == n for t, n in s["published"].items())
    assert M.nonfinite_actuator_ticks(s["bag"]) == 0
    _cl, res = _in_process(0, faults, lockstep_timeout_s=4.0)
    truth = bagmod.odometry_arrays(s["bag"])
    np.testing.assert_array_equal(truth["p_n"], res.p_n)
    assert s["landing"] == res.summary["landing"]


def test_a_dead_imu_takes_the_graph_s_guidance_to_abort_as_in_process(tmp_path):
    """The IMU stops in the descent: the navigation gives up on it after its sample timeout and goes on degraded; the
    guidance node learns it from /nav/status (it waits for the samples the navigation used, not for ones that never
    come) and aborts — the in-process run's flight, bit for bit."""
    faults = ["gyro:off@apogee+0.5"]
    _rc, s = _mission(tmp_path / "g", faults)
    assert s.get("completed"), sil.format_summary(s)
    assert any(ph == "ABORT" for _a, _b, ph in bagmod.phase_spans(s["bag"]))
    cl, res = _in_process(0, faults)
    assert any(g.phase == "ABORT" for g in cl.guidance_outputs)
    np.testing.assert_array_equal(bagmod.odometry_arrays(s["bag"])["p_n"], res.p_n)
    # recorded with the time each was seen: the navigation degraded, then guidance's ABORT abort_invalid_s later
    graph, ref = _detections(s, cl)
    assert graph == ref
    first = {(d["source"], d["name"]): d["t_s"] for d in reversed(s["detections"])}
    assert first[("nav", "degraded")] < first[("guidance", "ABORT")] <= first[("nav", "degraded")] + 0.6


def test_a_stalled_control_node_is_a_timeout_then_a_recovery(tmp_path):
    """control stalls 3 s (wall clock) in the descent: the sim gives up on /control/cmd after its 2 s lockstep timeout
    (a fault event, the safe command), takes it back when it answers again (fault_cleared), and the run completes with
    every published message in the bag. A wall-clock fault: what the vehicle does is not asserted."""
    from vtvl_bringup.campaign import faults as M

    rc, s = _mission(tmp_path / "g", ["control:stall@apogee+0.5"])
    assert rc == 0, sil.format_summary(s)
    kinds = [(e["name"], e["values"].get("kind"), e["values"].get("topic")) for e in s["events"]]
    assert ("fault", "lockstep_timeout", "/control/cmd") in kinds
    assert ("fault_cleared", "lockstep_recovered", "/control/cmd") in kinds
    counts = bagmod.message_counts(s["bag"])
    assert all(counts.get(t, 0) == n for t, n in s["published"].items())
    assert M.nonfinite_actuator_ticks(s["bag"]) == 0 and s["killed_nodes"] == {}


def test_lockstep_resumes_after_the_navigation_stalls(tmp_path):
    """The navigation stalls 3 s (wall clock) in the descent: the sim gives it (and guidance and control behind it) up
    after 2 s, then, as they send again, waits while they work off their backlog, and takes them back (before: they
    stayed ~100 ticks behind to the end, the sim racing on at 10 ms a tick)."""
    from vtvl_bringup.campaign import faults as M

    rc, s = _mission(tmp_path / "g", ["nav:stall@apogee+0.5"])
    assert rc == 0, sil.format_summary(s)
    ev = [
        (e["name"], e["values"].get("topic")) for e in s["events"] if e["values"].get("kind", "").startswith("lockstep")
    ]
    for topic in ("/nav/odom", "/control/cmd", "/guidance/motor"):
        assert ("fault", topic) in ev and ("fault_cleared", topic) in ev, ev
    counts = bagmod.message_counts(s["bag"])
    assert all(counts.get(t, 0) == n for t, n in s["published"].items())
    assert M.nonfinite_actuator_ticks(s["bag"]) == 0
