"""Compile a filter's numba kernels before a node joins the lockstep graph.

The first call of an ``@njit(cache=True)`` function compiles it (seconds on a fresh machine, before the
on-disk cache exists). In the graph that would happen mid-flight, inside a lockstep tick, and look like a
dead node. The node therefore flies a throwaway Navigator through every code path (alignment, pad
updates, liftoff, flight with barometer, rangefinder and GNSS updates) before it subscribes to anything.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from vtvl_nav.bench import synthetic_ticks
from vtvl_nav.config import NavConfig
from vtvl_nav.interface import FilterCore, GnssSample, ImuSample, RangeSample
from vtvl_nav.navigator import Navigator

__all__ = ["warm_up"]


def warm_up(make_core: Callable[[NavConfig], FilterCore], cfg: NavConfig) -> None:
    """Run a throwaway filter over synthetic data so that every kernel it uses is compiled."""
    pad = dataclasses.replace(cfg.pad, align_time_s=max(2 * cfg.lockstep.tick_s, 0.05))
    # every sensor path, whichever the node's configuration uses
    rng = dataclasses.replace(cfg.range, enabled=True)
    wcfg = dataclasses.replace(cfg, pad=pad, range=rng, gnss=dataclasses.replace(cfg.gnss, enabled=True))
    nav = Navigator(wcfg, make_core(wcfg))
    ticks = synthetic_ticks(wcfg, 12)
    for tick in ticks[:8]:
        nav.step(tick)
    eye = np.eye(3)
    for tick in ticks[8:]:  # "liftoff": specific force above g, then a range reading and a GNSS fix
        tick.imu = [ImuSample(s.t_s, s.gyro_rad_s, s.accel_m_s2 * 2.0) for s in tick.imu]
        tick.range = [RangeSample(tick.t_s, 1.0)]
        tick.gnss = [GnssSample(tick.t_s - 0.01, np.zeros(3), eye, np.zeros(3), eye * 0.01)]
        nav.step(tick)
