#!/usr/bin/env python3
"""Print real-time factors: the plant in-process, and ballistic flights through the node graph.

Targets (issue 2): plant alone >= 100x real time on one core; a ballistic graph run >= 5x.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.report import bench  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case")
    ap.add_argument("--plant-only", action="store_true", help="plant and nav cores only, no graph runs")
    a = ap.parse_args()
    p = bench.plant_rtf(repeat=max(a.repeat, 3))
    print(
        f"plant in-process  : {p['rtf_median']:7.0f}x real time (best {p['rtf_best']:.0f}x), "
        f"{p['tick_ms_median']:.3f} ms per {p['ticks']}-tick flight tick   [target >= 100x]"
    )
    v = bench.plant_rtf(repeat=max(a.repeat, 3), aero=False)
    print(f"plant, aero off   : {v['rtf_median']:7.0f}x real time")
    from vtvl_nav.bench import bench_core
    from vtvl_nav.ekf import QuaternionEKF
    from vtvl_nav.riekf import RIEKF

    for name, core in (("riekf", RIEKF), ("ekf", QuaternionEKF)):
        b = bench_core(core)
        print(
            f"nav {name:5s}         : {b['predict_us']:6.1f} us/predict, {b['baro_update_us']:6.1f} us/baro update, "
            f"{b['position_update_us']:6.1f} us/position update, {b['tick_flight_us']:6.1f} us/flight tick, "
            f"{b['tick_us']:6.1f} us/pad tick   [target <= 1000 us per 20 ms tick]"
        )
    if a.plant_only:
        return 0
    for label, ctrl, rec, nav in (
        ("graph, sim + recorder        ", "none", True, "none"),
        ("graph, sim + open_loop + rec.", "open_loop", True, "none"),
        ("graph, sim + riekf + rec.    ", "none", True, "riekf"),
        ("graph, sim only              ", "none", False, "none"),
    ):
        g = bench.graph_rtf(controller=ctrl, record=rec, repeat=a.repeat, nav=nav)
        print(
            f"{label}: {g['rtf_loop_median']:7.1f}x real time in the sim loop, "
            f"{g['rtf_incl_startup_median']:.1f}x including process start-up   [target >= 5x]"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
