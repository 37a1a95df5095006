"""TickAssembler: a tick is released exactly when every sample it expects has arrived, in order."""

from __future__ import annotations

import numpy as np

from vtvl_common.params import from_flat
from vtvl_common.timing import sample_times
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import GnssSample
from vtvl_nav.ticks import TickAssembler

NS = 1_000_000_000
Z = np.zeros(3)


def _cfg(**kw) -> NavConfig:
    return from_flat(NavConfig, kw)


def _feed_tick(a: TickAssembler, k: int, cfg: NavConfig, baro=True):
    t0, t1 = (k - 1) * cfg.lockstep.tick_s, k * cfg.lockstep.tick_s
    for t in sample_times(t0, t1, cfg.imu.rate_hz):
        a.add_imu(round(t * NS), Z, Z)
    if baro:
        for t in sample_times(t0, t1, cfg.baro.rate_hz):
            a.add_baro(round(t * NS), 101325.0)


def test_ticks_release_in_order_only_when_complete():
    cfg = _cfg()
    a = TickAssembler(cfg)
    a.announce(0)
    (t0,) = a.ready()
    assert t0.t_s == 0.0 and not t0.imu  # tick 0 has no samples
    a.announce(20_000_000)
    _feed_tick(a, 1, cfg, baro=False)
    assert a.ready() == []  # the baro sample stamped t_1 is still missing
    assert a.waiting_for() == (20_000_000, {"imu": 0, "baro": 1, "gnss": 0, "range": 0})
    a.add_baro(20_000_000, 101300.0)
    (t1,) = a.ready()
    assert [s.t_s for s in t1.imu] == [0.005, 0.01, 0.015, 0.02] and t1.baro[0].pressure_pa == 101300.0


def test_samples_before_the_clock_are_kept_and_late_ones_after_force_dropped():
    cfg = _cfg()
    a = TickAssembler(cfg)
    _feed_tick(a, 1, cfg)  # samples of tick 1 before /clock(t_1)
    a.announce(20_000_000)
    assert [t.t_s for t in a.ready()] == [0.0, 0.02]
    a.announce(40_000_000)
    forced = a.force()  # timeout: nothing arrived
    assert forced.t_s == 0.04 and not forced.imu
    _feed_tick(a, 2, cfg)  # too late: dropped, never re-released
    assert a.ready() == []


def test_end_of_flight_releases_the_partial_final_tick():
    cfg = _cfg()
    a = TickAssembler(cfg)
    a.announce(0)
    a.ready()
    a.announce(20_000_000)
    a.add_imu(5_000_000, Z, Z)  # touchdown at 7 ms: no more samples this tick
    a.end_at(7_000_000)
    (t1,) = a.ready()
    assert len(t1.imu) == 1 and not t1.baro


def test_gnss_belongs_to_the_tick_of_its_publication():
    cfg = _cfg(**{"gnss.enabled": True, "gnss.rate_hz": 10.0, "gnss.latency_s": 0.1})
    a = TickAssembler(cfg)
    assert a.tick_of("gnss", 100_000_000) == 10  # measured at 0.1 s, published at 0.2 s
    for k in range(0, 11):
        a.announce(k * 20_000_000)
        if k:
            _feed_tick(a, k, cfg)
    released = a.ready()
    assert [t.t_s for t in released] == [round(0.02 * k, 10) for k in range(10)]  # tick 10 awaits the fix
    a.add_gnss(100_000_000, GnssSample(0.1, Z, np.eye(3), Z, np.eye(3)))
    (t10,) = a.ready()
    assert t10.gnss[0].t_s == 0.1


def test_warm_up_runs_every_path_of_both_filters():
    from vtvl_nav.ekf import QuaternionEKF
    from vtvl_nav.riekf import RIEKF
    from vtvl_nav.warmup import warm_up

    for core in (RIEKF, QuaternionEKF):
        warm_up(core, _cfg(**{"gnss.enabled": True}))  # raises if a path is broken


def test_a_silent_sensor_costs_one_forced_tick_then_is_not_awaited_until_it_is_back():
    cfg = _cfg()
    a = TickAssembler(cfg)
    a.announce(0)
    a.ready()
    a.announce(20_000_000)
    _feed_tick(a, 1, cfg, baro=True)
    assert len(a.ready()) == 1
    # the IMU dies: tick 2 gets only its baro sample and has to be forced once ...
    a.announce(40_000_000)
    a.add_baro(40_000_000, 101325.0)
    assert a.ready() == [] and a.waiting_for() == (40_000_000, {"imu": 4, "baro": 0, "gnss": 0, "range": 0})
    assert a.force().t_s == 0.04 and a.lost == {"imu"}
    # ... after which ticks with only baro complete at once
    a.announce(60_000_000)
    a.add_baro(60_000_000, 101325.0)
    (t3,) = a.ready()
    assert t3.t_s == 0.06 and not t3.imu
    # the IMU comes back: awaited again
    a.announce(80_000_000)
    a.add_imu(65_000_000, Z, Z)
    assert not a.lost
    a.add_baro(80_000_000, 101325.0)
    assert a.ready() == []  # still missing 3 IMU samples of tick 4
