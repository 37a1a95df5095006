"""DetectionLog: the edges of a node's health as events (vtvl_common.detections)."""

from __future__ import annotations

import pytest

from vtvl_common.detections import RECOVERED, DetectionLog

DT = 0.02


def _run(log: DetectionLog, states, values=None):
    out = []
    for k, st in enumerate(states):
        out += log.step(k * DT, st, (values[k] if values else None))
    return out


def test_a_state_episode_starts_and_recovers_once():
    log = DetectionLog("nav", {"degraded": 2}, quiet_s=0.1)
    states = ["flight"] * 10 + ["degraded"] * 5 + ["flight"] * 20
    ev = _run(log, states)
    assert [(d.name, d.level) for d in ev] == [("degraded", 2), (RECOVERED, 0)]
    start, end = ev
    assert start.t_s == pytest.approx(10 * DT) and start.values["from"] == "flight" and start.source == "nav"
    # the recovery is stamped at the first good tick, reported once the state has stayed away quiet_s
    assert end.t_s == pytest.approx(15 * DT)
    assert end.values["from"] == "degraded" and end.values["lasted_s"] == pytest.approx(5 * DT)


def test_a_flickering_state_is_one_episode_and_a_long_gap_two():
    log = DetectionLog("nav", {"degraded": 2}, quiet_s=0.1)  # 5 ticks
    flicker = ["flight", "degraded", "flight", "flight", "degraded", "flight", "degraded"]
    ev = _run(log, flicker + ["flight"] * 10 + ["degraded"] + ["flight"] * 10)
    names = [d.name for d in ev]
    assert names == ["degraded", RECOVERED, "degraded", RECOVERED]
    assert ev[0].t_s == pytest.approx(1 * DT) and ev[1].t_s == pytest.approx(7 * DT)  # the last bad tick's end
    assert ev[2].t_s == pytest.approx(17 * DT)


def test_one_bad_state_to_another_is_an_event_of_its_own():
    log = DetectionLog("control", {"nav_invalid": 2, "no_setpoint": 1}, quiet_s=0.0)
    ev = _run(log, ["ok", "nav_invalid", "nav_invalid", "no_setpoint", "ok", "ok"])
    assert [(d.name, d.values.get("from")) for d in ev] == [
        ("nav_invalid", "ok"),
        ("no_setpoint", "nav_invalid"),
        (RECOVERED, "no_setpoint"),
    ]


def test_a_recovery_in_the_last_quiet_s_is_not_reported():
    log = DetectionLog("nav", {"degraded": 2}, quiet_s=1.0)
    ev = _run(log, ["degraded"] * 3 + ["flight"] * 10)  # 0.2 s good: not yet a recovery
    assert [d.name for d in ev] == ["degraded"]


def test_counters_give_an_event_when_they_start_moving():
    log = DetectionLog("nav", {}, counters=("baro_gated", "imu_gap"), quiet_s=0.1)
    gated = [0, 0, 1, 2, 3, 3, 3, 3, 3, 3, 3, 4, 4]  # moves at 2..4, then again at 11 after 7 quiet ticks
    ev = _run(log, ["flight"] * len(gated), [{"baro_gated": g, "imu_gap": 0} for g in gated])
    assert [(d.name, d.values["count"], round(d.t_s / DT)) for d in ev] == [("baro_gated", 1, 2), ("baro_gated", 4, 11)]
    assert all(d.level == 1 for d in ev)


def test_counters_not_watched_nan_or_missing_give_nothing():
    log = DetectionLog("control", {}, counters=("fallback",))
    vals = [{"saturated_ticks": k} for k in range(5)] + [{"fallback": float("nan")}, {}]
    assert _run(log, ["ok"] * len(vals), vals) == []


def test_flags_count_the_ticks_that_carry_them():
    log = DetectionLog("guidance", {"ABORT": 2}, flags=("landing_motor_failed",), quiet_s=0.1)
    phases = ["LANDING_BURN"] * 3 + ["ABORT"] * 4
    vals = [{}] * 3 + [{"landing_motor_failed": 1.0}] * 4
    ev = _run(log, phases, vals)
    assert [(d.name, d.values) for d in ev] == [
        ("ABORT", {"from": "LANDING_BURN"}),
        ("landing_motor_failed", {"count": 1}),
    ]
    assert ev[0].as_dict() == {"t_s": 3 * DT, "source": "guidance", "name": "ABORT", "level": 2, "from": "LANDING_BURN"}


def test_a_negative_quiet_time_is_refused():
    with pytest.raises(ValueError, match="quiet_s"):
        DetectionLog("nav", {}, quiet_s=-1.0)
