"""Plots from a synthetic bag: PNG files written, events marked, decoded arrays and angles correct."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from conftest import EVENTS, JOINTS, actuator_values, range_reading, traj, write_flight_bag

from vtvl_bringup.record import bag as B
from vtvl_bringup.report import plot as P
from vtvl_common import quaternion as quat

NAMES = {"summary", "altitude", "velocity", "attitude", "gimbal", "wheel", "thrust", "imu", "baro", "range"}


def test_plot_bag_writes_pngs(flight_bag, tmp_path):
    path, _counts = flight_bag
    out = P.plot_bag(path, tmp_path / "plots")
    assert set(out) == NAMES
    for p in out.values():
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_events_marked_on_every_axis(flight_bag):
    path, _ = flight_bag
    flight = P.load_flight(path)
    assert [(e.t_s, e.name) for e in flight.events] == [(pytest.approx(t), n) for t, n, _ in EVENTS]
    assert flight.events[0].values == {"t_s": "0.100"}
    figs = P.figures(flight)
    try:
        for name, fig in figs.items():
            for ax in fig.axes:
                if ax.get_ylabel().startswith("torque") and name == "summary":
                    continue  # twin axis of the summary's wheel panel shares the events of its host
                marks = {
                    ln.get_gid(): ln.get_xdata()[0] for ln in ax.lines if (ln.get_gid() or "").startswith("event:")
                }
                assert marks == {f"event:{n}": pytest.approx(t) for t, n, _ in EVENTS}, (name, ax.get_title())
        labels = [t.get_text().strip() for t in figs["altitude"].axes[0].texts]
        assert labels == [n for _t, n, _ in EVENTS]
    finally:
        for fig in figs.values():
            plt.close(fig)


def test_decoded_arrays_match_the_written_trajectory(flight_bag):
    path, counts = flight_bag
    f = P.load_flight(path)
    t = f.truth["t_s"]
    assert len(t) == counts["/truth/odom"]
    z, vz, phi = traj(t)
    np.testing.assert_allclose(f.truth["p_n"][:, 2], z, atol=1e-12)
    np.testing.assert_allclose(f.truth["v_n"][:, 2], vz, atol=1e-12)
    ang = P.attitude_angles(f.truth["q_nb"])
    np.testing.assert_allclose(ang["roll_rad"], phi, atol=1e-12)
    np.testing.assert_allclose(ang["tilt_rad"], np.abs(phi), atol=1e-7)
    ta = f.actuators["t_s"]
    pos, vel, eff = (np.array(a) for a in zip(*[actuator_values(x) for x in ta]))
    for j, name in enumerate(JOINTS):
        np.testing.assert_allclose(f.actuators["joints"][name]["position"], pos[:, j], atol=1e-12)
        np.testing.assert_allclose(f.actuators["joints"][name]["velocity"], vel[:, j], atol=1e-12)
        np.testing.assert_allclose(f.actuators["joints"][name]["effort"], eff[:, j], atol=1e-12)
    assert len(f.imu["t_s"]) == counts["/imu"] and len(f.baro["t_s"]) == counts["/baro"]
    # the rangefinder's readings, no-return (+inf) ones included, at their stamps (float32 on the wire)
    tr = f.range["t_s"]
    assert len(tr) == counts["/range"] and np.isposinf(f.range["range_m"]).any()
    np.testing.assert_allclose(f.range["range_m"], [range_reading(x) for x in tr], rtol=1e-6)
    assert set(f.range["max_range_m"]) == {12.0}


def test_attitude_angles_against_composed_rotations():
    rng = np.random.default_rng(3)
    ex, ey, ez = np.eye(3)
    for _ in range(50):
        roll, pitch, yaw = rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-3.0, 3.0)
        q = quat.mul(
            quat.from_axis_angle(ez, yaw), quat.mul(quat.from_axis_angle(ey, pitch), quat.from_axis_angle(ex, roll))
        )
        a = P.attitude_angles(q[None, :])
        np.testing.assert_allclose(
            [a["roll_rad"][0], a["pitch_rad"][0], a["yaw_rad"][0]], [roll, pitch, yaw], atol=1e-9
        )
        # tilt = angle between body z (rotated into n) and the vertical
        zb_n = quat.rotate(q, ez)
        assert a["tilt_rad"][0] == pytest.approx(np.arccos(zb_n[2]), abs=1e-7)


def test_body_frame_twist_rotated_to_nav(tmp_path, msgs):
    """REP 103: with child_frame_id = base_link the linear twist is in body axes; arrays give v in n."""
    q = quat.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.4)
    v_n = np.array([1.0, -2.0, 3.0])
    v_b = quat.rotate_inv(q, v_n)
    with B.BagWriter(tmp_path / "b") as w:
        w.add_topic("/truth/odom", "nav_msgs/msg/Odometry")
        w.write("/truth/odom", 0, msgs.odom(0, (0, 0, 0), v_b, q, child="base_link"))
    np.testing.assert_allclose(B.odometry_arrays(tmp_path / "b")["v_n"][0], v_n, atol=1e-12)


def test_truncated_bag_still_plots(tmp_path):
    bag = tmp_path / "t"
    w, _ = write_flight_bag(bag, chunk_size_bytes=4096)
    (bag / "metadata.yaml").unlink()
    mcap = B.mcap_file(bag)
    with open(mcap, "r+b") as f:
        f.truncate(mcap.stat().st_size * 2 // 3)
    out = P.plot_bag(bag, tmp_path / "p")
    assert all(p.stat().st_size > 10_000 for p in out.values())
    f = P.load_flight(bag)
    assert 0 < len(f.truth["t_s"]) < w.counts["/truth/odom"]


def test_missing_topics_give_empty_plots(tmp_path, msgs):
    with B.BagWriter(tmp_path / "c") as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        w.write("/clock", 0, msgs.clock(0))
    out = P.plot_bag(tmp_path / "c", tmp_path / "p")
    assert set(out) == NAMES


def test_guidance_phases_shaded_on_the_altitude_plot(tmp_path, msgs):
    # /guidance/status: one message per tick, message = the phase; the spans run from a phase's first tick to the
    # next phase's first tick
    plan = [(0.0, "PAD"), (0.02, "PAD"), (0.04, "ASCENT"), (0.06, "ASCENT"), (0.08, "COAST"), (0.10, "COAST")]
    with B.BagWriter(tmp_path / "g") as w:
        w.add_topic("/guidance/status", "diagnostic_msgs/msg/DiagnosticArray")
        for t, ph in plan:
            t_ns = round(t * 1e9)
            w.write("/guidance/status", t_ns, msgs.events(t_ns, "guidance/trajectory", ph, {"cost": "1"}))
    spans = B.phase_spans(tmp_path / "g")
    assert [(round(a, 3), round(b, 3), p) for a, b, p in spans] == [
        (0.0, 0.04, "PAD"),
        (0.04, 0.08, "ASCENT"),
        (0.08, 0.10, "COAST"),
    ]
    f = P.load_flight(tmp_path / "g")
    assert f.phases == spans
    fig = P.figures(f)["altitude"]
    try:
        shaded = sorted(p.get_gid() for p in fig.axes[0].patches if (p.get_gid() or "").startswith("phase:"))
        assert shaded == ["phase:ASCENT", "phase:COAST", "phase:PAD"]
    finally:
        plt.close("all")


def test_a_flight_with_faults_gets_its_timeline(tmp_path, msgs):
    """faults.png: the injected window from fault_start to fault_end, the sim's fault event, and each detection of
    /gnc/events on its node's row at its time; a flight without any (the other tests) has no such figure."""
    D = "diagnostic_msgs/msg/DiagnosticArray"
    with B.BagWriter(tmp_path / "f") as w:
        w.add_topic("/vehicle/events", D)
        w.add_topic("/gnc/events", D)
        for t, name, values in [(1.0, "fault_start", {"fault": "baro:stuck@1"}), (1.5, "fault", {"kind": "x"}),
                                (2.0, "fault_end", {"fault": "baro:stuck@1"})]:  # fmt: skip
            w.write("/vehicle/events", round(t * 1e9), msgs.events(round(t * 1e9), name, name, values, level=1))
        for t, src, name, level, values in [(1.2, "nav", "baro_frozen", 1, {"count": "3"}),
                                            (1.6, "guidance", "ABORT", 2, {"from": "DESCENT"}),
                                            (2.5, "nav", "recovered", 0, {"from": "degraded"})]:  # fmt: skip
            w.write("/gnc/events", round(t * 1e9), msgs.events(round(t * 1e9), name, src, values, level=level))
    dets = B.detections(tmp_path / "f")
    assert [(d["t_s"], d["source"], d["name"], d["level"]) for d in dets] == [
        (pytest.approx(1.2), "nav", "baro_frozen", 1),
        (pytest.approx(1.6), "guidance", "ABORT", 2),
        (pytest.approx(2.5), "nav", "recovered", 0),
    ]
    assert dets[0]["count"] == "3"
    figs = P.figures(P.load_flight(tmp_path / "f"))
    try:
        ax = figs["faults"].axes[-1]
        rows = {t.get_text(): t.get_position()[1] for t in ax.get_yticklabels()}
        marks = {ln.get_gid(): (ln.get_xdata()[0], ln.get_ydata()[0]) for ln in ax.lines if ln.get_gid()}
        assert marks["detection:baro_frozen"] == (pytest.approx(1.2), rows["nav"])
        assert marks["detection:ABORT"] == (pytest.approx(1.6), rows["guidance"])
        assert marks["detection:recovered"] == (pytest.approx(2.5), rows["nav"])
        bars = [ln for ln in ax.lines if ln.get_linewidth() == 6]
        assert len(bars) == 1 and list(bars[0].get_xdata()) == [pytest.approx(1.0), pytest.approx(2.0)]
        assert list(bars[0].get_ydata()) == [rows["injected"]] * 2
        sim = [ln for ln in ax.lines if ln.get_marker() == "x"]
        assert len(sim) == 1 and sim[0].get_ydata()[0] == rows["sim"]
    finally:
        plt.close("all")
