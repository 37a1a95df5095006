"""Test helper: a plant flight recorded as the graph would record it, without DDS.

Messages are built with the sim node's and the nav node's own conversion functions
(``vtvl_common.ros.conversions``) and serialised with rclpy, in the sim node's publication order; a
``params.yaml`` with the ``vtvl_nav`` section is written next to the bag as ``run_sil`` does. The nav node's
input path is mirrored by :func:`node_ticks` (its callbacks: ``cv.imu_arrays``, ``cv.gnss_fix_fields``,
``ExactSync``, ``end_at``) — the reference the replay must reproduce.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message

from vtvl_bringup import paths
from vtvl_bringup.campaign import nav as C
from vtvl_bringup.campaign.runner import iter_outputs
from vtvl_bringup.record import bag as B
from vtvl_common.geodesy import enu_to_geodetic
from vtvl_common.lockstep import ExactSync
from vtvl_common.params import flatten, params_yaml
from vtvl_common.ros import conversions as cv
from vtvl_common.verdict import END_EVENT
from vtvl_nav.gnss import gnss_sample
from vtvl_nav.outputs import odom_covariances
from vtvl_nav.ticks import TickAssembler
from vtvl_sim.plant import Plant

TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/imu": "sensor_msgs/msg/Imu",
    "/baro": "sensor_msgs/msg/FluidPressure",
    "/range": "sensor_msgs/msg/Range",
    "/gnss/fix": "sensor_msgs/msg/NavSatFix",
    "/gnss/vel": "geometry_msgs/msg/TwistWithCovarianceStamped",
    "/truth/odom": "nav_msgs/msg/Odometry",
    "/vehicle/events": "diagnostic_msgs/msg/DiagnosticArray",
    "/nav/odom": "nav_msgs/msg/Odometry",
    "/nav/status": "diagnostic_msgs/msg/DiagnosticArray",
}


def sim_messages(sc: C.Scenario, seed: int):
    """``[(tick index, [(topic, msg), ...])]`` as the sim node publishes them, plus vehicle and NavConfig."""
    vehicle = C.vehicle_for(sc)
    nav = C.run_nav_config(sc, seed, vehicle)  # the run's NavConfig (surveyed pad heading of the seed), as recorded
    plant = Plant.from_config(vehicle, paths.config_dir(), seed)
    tick_ns = round(vehicle.integration.tick_s * 1e9)
    g, a = vehicle.gnss, vehicle.atmosphere
    pos_cov = np.diag([g.horizontal_std_m**2, g.horizontal_std_m**2, g.vertical_std_m**2])
    vel_cov = np.eye(3) * g.velocity_std_m_s**2
    ticks = []
    for k, out in enumerate(iter_outputs(plant, None, vehicle)):
        t_ns = k * tick_ns
        msgs = [("/clock", cv.clock_msg(t_ns))]
        for t, gyro, accel in out.imu:
            msgs.append(("/imu", cv.imu_msg(cv.ns_from_s(t), gyro, accel, 1e-6, 1e-3)))
        for t, p in out.baro:
            msgs.append(("/baro", cv.baro_msg(cv.ns_from_s(t), p, 4.0)))
        for t, r in out.range:
            msgs.append(("/range", cv.range_msg(cv.ns_from_s(t), r, vehicle.rangefinder)))
        for fix in out.gnss:
            t_fix = cv.ns_from_s(fix.t_s)
            lat, lon, alt = enu_to_geodetic(fix.p_n, a.latitude_rad, g.pad_longitude_rad, a.pad_altitude_m)
            msgs.append(("/gnss/fix", cv.gnss_fix_msg(t_fix, lat, lon, alt, pos_cov)))
            msgs.append(("/gnss/vel", cv.gnss_vel_msg(t_fix, fix.v_n, vel_cov)))
        tr = out.truth
        msgs.append(("/truth/odom", cv.odom_msg(t_ns, tr.p_n, tr.v_n, tr.q_nb, tr.omega_b)))
        for ev in out.events:
            msgs.append(("/vehicle/events", cv.event_msg(cv.ns_from_s(ev.t_s), ev.name, ev.message, ev.values)))
        ticks.append((k, msgs))
    return ticks, vehicle, nav


def node_ticks(msg_stream, nav):
    """The Ticks the nav node builds from a message stream (its callbacks, verbatim)."""
    asm = TickAssembler(nav)
    out = []

    def on_gnss(t_ns, parts):
        _, lat, lon, alt, p_cov = cv.gnss_fix_fields(parts["fix"])
        _, v_n, v_cov = cv.gnss_vel_fields(parts["vel"])
        asm.add_gnss(t_ns, gnss_sample(t_ns, lat, lon, alt, p_cov, v_n, v_cov, nav.site))

    sync = ExactSync(["fix", "vel"], on_gnss)
    for topic, m in msg_stream:
        if topic == "/clock":
            asm.announce(cv.stamp_ns(m.clock))
        elif topic == "/imu":
            asm.add_imu(*cv.imu_arrays(m))
        elif topic == "/baro":
            asm.add_baro(cv.stamp_ns(m.header.stamp), m.fluid_pressure)
        elif topic == "/range" and nav.range.enabled:
            asm.add_range(cv.stamp_ns(m.header.stamp), float(m.range))
        elif topic in ("/gnss/fix", "/gnss/vel") and nav.gnss.enabled:
            sync.add(topic.rsplit("/", 1)[1], cv.stamp_ns(m.header.stamp), m)
        elif topic == "/vehicle/events":
            for t_ns, name, _msg, _v in cv.event_fields(m):
                if name == END_EVENT:
                    asm.end_at(t_ns)
        out.extend(asm.ready())
    return out


def nav_messages(states, nav, filter_name):
    """/nav/odom and /nav/status for NavStates, as NavNode.publish builds them."""
    out = []
    for s in states:
        t_ns = cv.ns_from_s(s.t_s)
        pose_cov, twist_cov = odom_covariances(s, nav)
        out.append((t_ns, "/nav/odom", cv.odom_msg(t_ns, s.p_n, s.v_n, s.q_nb, s.omega_b, pose_cov, twist_cov)))
        out.append((t_ns, "/nav/status", cv.nav_status_msg(t_ns, filter_name, s.mode, s.counters)))
    return out


def write_bag(run_dir: Path, ticks, nav, extra=(), reorder=None, params=True) -> Path:
    """Write the messages to ``run_dir/bag`` (+ ``run_dir/params.yaml``); ``reorder(list) -> list`` permutes
    each tick's messages (the recorder's arrival order need not be the publication order)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / "bag"
    extra_by_tick: dict[int, list] = {}
    tick_ns = round(nav.lockstep.tick_s * 1e9)
    for t_ns, topic, m in extra:
        extra_by_tick.setdefault(t_ns // tick_ns, []).append((topic, m))
    with B.BagWriter(path, flush_period_s=1e9) as w:
        used = {t for _, msgs in ticks for t, _ in msgs} | {t for _, t, _ in extra}
        for topic in TOPICS:
            if topic in used:
                w.add_topic(topic, TOPICS[topic], [B.make_qos(depth=1000, transient_local=True)])
        for k, msgs in ticks:
            msgs = list(msgs) + extra_by_tick.get(k, [])
            if reorder is not None:
                msgs = reorder(msgs)
            for topic, m in msgs:
                st = m.clock if topic == "/clock" else m.header.stamp
                w.write(topic, cv.stamp_ns(st), bytes(serialize_message(m)))
    if params:
        (run_dir / "params.yaml").write_text(params_yaml({"vtvl_nav": flatten(nav)}))
    return path
