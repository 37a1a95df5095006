#!/usr/bin/env python3
"""Print real-time factors and compute times: the plant in-process, the nav cores, every controller
(compute per tick p50/p99/max and the in-process real-time factor of a windy flight with the RIEKF), and
flights through the node graph.

Targets: plant alone >= 100x real time on one core; a ballistic graph run >= 5x; NMPC p99 <= 20 ms per tick
(target 10 ms), linear MPC p99 <= 2 ms (target 1 ms); in-process flight with the RIEKF and an LQR or PID
>= 50x; the graph with nav and control in the loop >= 5x.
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
    ap.add_argument("--plant-only", action="store_true", help="plant, nav and control cores only, no graph runs")
    ap.add_argument("--controllers", default="all", help="comma-separated controller names, or 'all'")
    a = ap.parse_args()
    p = bench.plant_rtf(repeat=max(a.repeat, 3))
    print(
        f"plant in-process  : {p['rtf_median']:7.0f}x real time (best {p['rtf_best']:.0f}x), "
        f"{p['tick_ms_median']:.3f} ms per {p['ticks']}-tick flight tick   [target >= 100x]"
    )
    v = bench.plant_rtf(repeat=max(a.repeat, 3), aero=False)
    print(f"plant, aero off   : {v['rtf_median']:7.0f}x real time")
    from vtvl_nav.bench import bench_core
    from vtvl_nav.registry import FILTERS, make_core

    for name in FILTERS:
        b = bench_core(lambda cfg, name=name: make_core(name, cfg), n=500 if name == "ukf" else 2000)
        print(
            f"nav {name:5s}         : {b['predict_us']:7.1f} us/predict, {b['baro_update_us']:7.1f} us/baro update, "
            f"{b['position_update_us']:7.1f} us/position update; flight tick {b['tick_flight_p50_us']:7.1f} / "
            f"{b['tick_flight_p99_us']:7.1f} / {b['tick_flight_max_us']:7.1f} us (p50/p99/max), pad tick "
            f"{b['tick_us']:7.1f} us   [target <= 1000 us per 20 ms tick]"
        )
    from vtvl_control.registry import CONTROLLERS

    names = [c for c in CONTROLLERS if c != "none"] if a.controllers == "all" else a.controllers.split(",")
    for name in names:
        c = bench.controller_bench(name)
        target = {"nmpc": "   [p99 <= 20 ms, target 10]", "mpc_d": "   [p99 <= 2 ms]", "mpc_d_td": "   [p99 <= 2 ms]"}
        rtf_t = "   [>= 50x]" if name.startswith(("lqr", "pid", "vlqr")) else ""
        print(
            f"control {name:13s}: {c['p50_ms']:7.3f} / {c['p99_ms']:7.3f} / {c['max_ms']:7.3f} ms per tick "
            f"(p50/p99/max){target.get(name, '')}; flight with riekf in-process {c['rtf']:6.1f}x{rtf_t}"
            + (f"; {c['fallbacks']} fallbacks" if c["fallbacks"] else "")
        )
    for scheme in ("trajectory", "ignition"):
        g = bench.guidance_bench(scheme)
        solves = (
            f"{g['p50_ms']:6.2f} / {g['p99_ms']:6.2f} / {g['max_ms']:6.2f} ms per replan (p50/p99/max, "
            f"{g['replans']} replans)   [p99 <= 20 ms]"
            if g["replans"]
            else "no replans (the gamma table, then a vertical burn)"
        )
        print(f"guidance {scheme:10s}: {solves}; mission with riekf in-process {g['rtf']:5.1f}x ({g['verdict']})")
        print(
            f"guidance {scheme:10s}: fire decision {g['fire_p50_ms']:7.2f} / {g['fire_max_ms']:7.2f} ms per descent "
            f"tick (p50/max, {g['fire_ticks']} ticks)   [a tick is 20 ms]"
        )
    if a.plant_only:
        return 0
    for label, ctrl, rec, nav in (
        ("graph, sim + riekf + lqr_d_td", "lqr_d_td", True, "riekf"),
        ("graph, sim + truth + lqr_d_td", "lqr_d_td", True, "truth"),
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
