#!/usr/bin/env python3
"""Quick study of the controllers over the ascent burn (a stop-gap before scripts/compare.py).

    scripts/quick_control_study.py truth 20 none,lqr_d,lqr_d_td      # NAV RUNS CONTROLLERS

Per controller: RUNS in-process flights (seeds 0..RUNS-1; wind 0-2 m/s from a random direction drawn from
the seed, turbulence 0.2 m/s), each to the end of the ascent burn, with the same nav and control cores as
the graph (vtvl_bringup.campaign.runner.ClosedLoop). Prints a Markdown table: runs that tumbled (tilt > 30 deg after
the first 0.5 s of the burn), worst and mean of the per-run max tilt, |v_xy| at burnout, and the law's
compute time per tick (p50 / p99).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

import numpy as np  # noqa: E402

from vtvl_bringup import paths  # noqa: E402
from vtvl_bringup.campaign.runner import ClosedLoop, run_in_process  # noqa: E402
from vtvl_common.params import from_flat, load_params_file  # noqa: E402
from vtvl_common.quaternion import tilt_angle  # noqa: E402
from vtvl_common.vehicle.config import VehicleConfig  # noqa: E402
from vtvl_nav.registry import FILTERS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("nav", choices=("truth", *FILTERS))
    ap.add_argument("runs", type=int)
    ap.add_argument("controllers", help="comma-separated names (run_sil.py --list-controllers)")
    a = ap.parse_args(argv)
    base = load_params_file(paths.default_vehicle_config(), "vtvl_sim")
    burn_end = 2.0 + 3.4
    print("| controller | runs | tumbled | max tilt (worst run) deg | mean of run-max tilt deg "
          "| v_xy at burnout max m/s | compute p50 / p99 ms |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name in a.controllers.split(","):
        tmax, vxy, comp, tumbled = [], [], [], 0
        for seed in range(a.runs):
            rng = np.random.default_rng(1000 + seed)
            over = {
                "integration.max_time_s": burn_end + 0.05,
                "wind.speed_m_s": float(rng.uniform(0, 2)),
                "wind.from_direction_rad": float(rng.uniform(-math.pi, math.pi)),
                "wind.turbulence_intensity_m_s": 0.2,
            }
            v = from_flat(VehicleConfig, {**base, **over}, source="study")
            cl = ClosedLoop(v, a.nav, name, config_dir=paths.config_dir())
            res = run_in_process(v, seed, cl, config_dir=paths.config_dir())
            burn = (res.t_s >= 2.0) & (res.t_s <= burn_end)
            til = np.array([math.degrees(tilt_angle(q)) for q in res.q_nb[burn]])
            tumbled += int(np.any(til[res.t_s[burn] >= 2.5] > 30.0))
            tmax.append(float(til.max()))
            vxy.append(float(np.hypot(*res.v_n[-1][:2])))
            comp += [c.compute_s for c in cl.commands]
        ms = np.array(comp) * 1e3
        print(
            f"| {name} | {a.runs} | {tumbled} | {max(tmax):.2f} | {np.mean(tmax):.2f} | {max(vxy):.2f} "
            f"| {np.percentile(ms, 50):.3f} / {np.percentile(ms, 99):.3f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
