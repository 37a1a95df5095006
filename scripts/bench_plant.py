#!/usr/bin/env python3
"""Real-time factor of the plant alone (sim seconds per wall second), one core, ballistic default flight.

Runs the default vehicle (``VehicleConfig()`` defaults, the F15 motors of ``src/vtvl_bringup/config``) with a
zero moment command from the pad to touchdown, once to warm up (numba compile/cache load excluded) and then
``--repeat`` times, and prints the best and median real-time factor and the wall time per tick.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from vtvl_sim.config import VehicleConfig
from vtvl_sim.plant import Plant

CONFIG_DIR = Path(__file__).resolve().parent.parent / "src" / "vtvl_bringup" / "config"


def run_once(cfg: VehicleConfig, seed: int) -> tuple[float, float, int]:
    """One flight; returns (sim seconds, wall seconds, ticks)."""
    plant = Plant.from_config(cfg, CONFIG_DIR, seed)
    zero = np.zeros(3)
    n = 0
    t_wall = time.perf_counter()
    while not plant.done:
        plant.step(zero, False)
        n += 1
    return plant.time_s, time.perf_counter() - t_wall, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5, help="timed runs after the warm-up")
    ap.add_argument("--no-aero", action="store_true", help="vacuum (aero off)")
    args = ap.parse_args()
    cfg = VehicleConfig(aero_enabled=not args.no_aero)
    run_once(cfg, 0)  # warm-up: numba compile / cache load
    rtf, per_tick = [], []
    for i in range(args.repeat):
        sim_s, wall_s, n = run_once(cfg, i + 1)
        rtf.append(sim_s / wall_s)
        per_tick.append(wall_s / n * 1e3)
    print(f"ballistic flight {sim_s:.2f} s sim, {n} ticks of {cfg.integration.tick_s * 1e3:.0f} ms")
    print(f"plant real-time factor: best {max(rtf):.0f}x, median {statistics.median(rtf):.0f}x")
    print(f"wall time per tick: best {min(per_tick):.3f} ms, median {statistics.median(per_tick):.3f} ms")


if __name__ == "__main__":
    main()
