"""The failure-injection matrix (issue 9): its cases, one case flown end to end, the table and the summary."""

from __future__ import annotations

import json

import pytest

from vtvl_bringup.campaign import faults as M
from vtvl_common.faults import parse_faults


def test_cases_cover_every_kind_and_phase_and_parse():
    full = M.cases([0, 1])
    n_act = len(M.ACTUATOR_KINDS) * (len(M.PHASES) - 1)  # airborne phases only
    assert len(full) == 2 * (4 * len(M.SENSOR_KINDS) * len(M.PHASES) + n_act + len(M.MOTOR_KINDS))
    parse_faults([c.spec for c in full])  # every spec is one the sim injects
    quick = M.cases([0], quick=True)
    assert len(quick) == 4 * len(M.SENSOR_KINDS) + len(M.ACTUATOR_KINDS) + len(M.MOTOR_KINDS)
    assert {c.phase for c in quick if c.target == "range"} == {"landing_burn"}


@pytest.mark.slow
def test_one_case_flies_and_is_detected():
    r = M.run_case(M.FaultCase("baro:stuck@apogee+0.5", "baro", "stuck", "descent", 0))
    assert r["completed"] and r["nan_commands"] == 0 and r["nonfinite_nav"] == 0
    assert r["verdict"] == "landed"  # the navigation drops the frozen barometer (tests/vtvl_nav/test_sensor_faults.py)
    # frozen after ten identical readings at 50 Hz: 9 repeats after the first, 0.18 s
    assert r["detection_s"] == pytest.approx(0.18, abs=0.03)


def test_table_and_summary():
    rs = [
        {"target": "baro", "kind": "stuck", "phase": "descent", "completed": True, "verdict": "landed",
         "detection_s": 0.2, "nan_commands": 0},
        {"target": "baro", "kind": "stuck", "phase": "descent", "completed": True, "verdict": "crashed",
         "detection_s": 0.4, "nan_commands": 0},
        {"target": "gyro", "kind": "off", "phase": "pad", "completed": False, "hung": True},
        {"target": "baro", "kind": "bias", "phase": "pad", "completed": True, "verdict": "landed", "graph": True,
         "bag_incomplete": True},
    ]  # fmt: skip
    t = M.table(rs)
    assert "| baro:stuck |" in t and "1 landed, 1 crashed (det 0.40 s)" in t and "1 hung (undetected)" in t
    assert "| baro:bias (graph) | 1 landed (bag incomplete) |" in t
    s = M.summary(rs)
    assert s == {"cases": 4, "completed": 3, "hung": 1, "nan_commands": 0, "bag_incomplete": 1, "landed": 2}
    json.dumps(s)
