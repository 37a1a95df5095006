"""The failure-injection matrix (issue 9): its cases, one case flown end to end, the table and the summary."""

from __future__ import annotations

import json

import pytest

from vtvl_bringup.campaign import faults as M
from vtvl_common.faults import parse_faults


def test_cases_cover_every_kind_and_phase_and_parse():
    full = M.cases([0, 1])
    n_act = len(M.ACTUATOR_KINDS) * (len(M.PHASES) - 1)  # airborne phases only
    n_node = len(M.NODES) * len(M.NODE_KINDS) * (len(M.PHASES) - 1)
    assert len(full) == 2 * (4 * len(M.SENSOR_KINDS) * len(M.PHASES) + n_act + len(M.MOTOR_KINDS) + n_node)
    parse_faults([c.spec for c in full])  # every spec is one the sim injects
    assert {(c.target, c.kind) for c in full} >= {(n, k) for n in M.NODES for k in ("nan", "kill")}
    assert ("gimbal", "rate") in {(c.target, c.kind) for c in full}
    quick = M.cases([0], quick=True)
    n_q = 4 * len(M.SENSOR_KINDS) + len(M.ACTUATOR_KINDS) + len(M.MOTOR_KINDS) + len(M.NODES) * len(M.NODE_KINDS)
    assert len(quick) == n_q
    stalls = M.graph_cases([0], quick=True)
    assert {c.target for c in stalls} == set(M.NODES) and {c.kind for c in stalls} == {"stall"}
    assert {c.phase for c in quick if c.target == "range"} == {"landing_burn"}


@pytest.mark.slow
def test_one_case_flies_and_is_detected():
    r = M.run_case(M.FaultCase("baro:stuck@apogee+0.5", "baro", "stuck", "descent", 0))
    assert r["completed"] and r["nan_commands"] == 0 and r["nonfinite_nav"] == 0
    assert r["verdict"] == "landed"  # the navigation drops the frozen barometer (tests/vtvl_nav/test_sensor_faults.py)
    # frozen after ten identical readings at 50 Hz: 9 repeats after the first, 0.18 s
    assert r["detection_s"] == pytest.approx(0.18, abs=0.03)
    # recorded as the navigation's event, at the same tick: what the graph's /gnc/events carries
    assert r["first_detection"] == "nav baro_frozen"
    assert r["first_detection_s"] == pytest.approx(r["detection_s"], abs=1e-9)


@pytest.mark.slow
def test_node_faults_in_process_are_caught_where_the_graph_catches_them():
    """A NaN estimate for 0.5 s in the descent: the control loop's input check sees it on its first tick (the safe
    command), nothing reaches an actuator, the flight lands. A NaN command: refused at the plant's input on every tick
    of its window. A control node killed in the descent: the flight goes on with the sim's safe command (and falls)."""
    nav = M.run_case(M.FaultCase("nav:nan@apogee+0.5+0.5", "nav", "nan", "descent", 0))
    assert nav["completed"] and nav["nan_commands"] == 0 and nav["refused_commands"] == 0
    assert nav["detection_s"] is not None and nav["detection_s"] < 0.05  # the first tick after the start
    assert nav["first_detection"] == "control nav_invalid"
    names = [(d["source"], d["name"]) for d in nav["detections"]]
    assert ("control", "recovered") in names[names.index(("control", "nav_invalid")) :]  # it came back
    ctl = M.run_case(M.FaultCase("control:nan@apogee+0.5+0.2", "control", "nan", "descent", 0))
    assert ctl["completed"] and ctl["nan_commands"] == 0
    assert ctl["refused_commands"] == 10  # 0.2 s of 20 ms ticks, each one refused
    dead = M.run_case(M.FaultCase("control:kill@apogee+0.5", "control", "kill", "descent", 0))
    assert dead["completed"] and dead["verdict"] == "crashed" and dead["nan_commands"] == 0
    assert 0.0 <= dead["detection_s"] < 0.02  # the first tick it does not answer: the tick after apogee + 0.5


@pytest.mark.slow
def test_a_landing_motor_that_does_not_light_is_an_abort_and_a_late_one_is_not():
    """Fired, and no thrust onset ignition_timeout_s after the nominal one: guidance enters ABORT (detected 0.5 s after
    the nominal onset, i.e. the ignition delay + the onset + 0.5 s after the fire command). A motor 0.2 s late lights
    within the timeout: no abort (guidance flies the burn it measures). One 0.8 s late lights after the timeout: the
    ABORT is undone when guidance sees the thrust, and the flight is not counted aborted. An actuator fault has its
    start on the flight's events (the plant records it), so its detection is looked for from there."""
    from vtvl_guidance.config import GuidanceConfig

    dud = M.run_case(M.FaultCase("landing_motor:none@0", "landing_motor", "none", "motor", 0))
    assert dud["completed"] and dud["guidance_aborted"] and dud["verdict"] == "aborted"
    timeout = GuidanceConfig().phases.ignition_timeout_s
    assert timeout < dud["detection_s"] < timeout + 0.4  # + the ignition delay and the onset, on 20 ms ticks
    assert dud["first_detection"] == "guidance ABORT" and dud["first_detection_s"] == pytest.approx(dud["detection_s"])
    assert "landing_motor_failed" in [d["name"] for d in dud["detections"]]
    late = M.run_case(M.FaultCase("landing_motor:late@0", "landing_motor", "late", "motor", 0))
    assert late["completed"] and not late["guidance_aborted"]
    assert late["fault_start_t_s"] is not None  # the fire command
    later = M.run_case(M.FaultCase("landing_motor:late=0.8@0", "landing_motor", "late", "motor", 0))
    assert later["completed"] and later["guidance_aborted"] and later["verdict"] != "aborted"
    seen = [d["name"] for d in later["detections"] if d["source"] == "guidance"]
    assert seen[:2] == ["ABORT", "landing_motor_failed"] and "landing_motor_late" in seen
    gim = M.run_case(M.FaultCase("gimbal:stuck@apogee+0.5", "gimbal", "stuck", "descent", 0))
    assert gim["completed"] and gim["fault_start_t_s"] is not None


def test_a_stall_is_refused_in_process():
    r = M.run_case(M.FaultCase("nav:stall@apogee", "nav", "stall", "descent", 0))
    assert not r["completed"] and "wall-clock fault" in r["error"]


def test_table_and_summary():
    rs = [
        {"target": "baro", "kind": "stuck", "phase": "descent", "completed": True, "verdict": "landed",
         "detection_s": 0.2, "nan_commands": 0, "first_detection": "nav baro_frozen"},
        {"target": "baro", "kind": "stuck", "phase": "descent", "completed": True, "verdict": "crashed",
         "detection_s": 0.4, "nan_commands": 0, "first_detection": "nav baro_frozen"},
        {"target": "baro", "kind": "stuck", "phase": "pad", "completed": True, "verdict": "landed",
         "detection_s": 0.4, "nan_commands": 0, "first_detection": "nav baro_gated"},
        {"target": "gyro", "kind": "off", "phase": "pad", "completed": False, "hung": True},
        {"target": "baro", "kind": "bias", "phase": "pad", "completed": True, "verdict": "landed", "graph": True,
         "bag_incomplete": True},
    ]  # fmt: skip
    t = M.table(rs)
    assert "| baro:stuck |" in t and "1 landed, 1 crashed (det 0.40 s)" in t and "1 hung (undetected)" in t
    assert "| baro:bias (graph) | 1 landed (bag incomplete) |" in t
    assert t.splitlines()[2].endswith("| nav baro_frozen |")  # the row's most common first detection
    assert t.splitlines()[3].endswith("|  |")  # none seen
    s = M.summary(rs)
    assert s == {"cases": 5, "completed": 4, "hung": 1, "nan_commands": 0, "bag_incomplete": 1, "landed": 3}
    json.dumps(s)
