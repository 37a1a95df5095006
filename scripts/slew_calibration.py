#!/usr/bin/env python3
"""Calibrate the plans' slew model (the attitude loop as the swing prediction sees it) against the closed loop.

Flies the nominal mission and ``--seeds`` dispersed ones in process, keeps every replan's swing prediction and the
truth's thrust direction, and replays the predictions with each follower of the grid (vtvl_bringup.campaign.slew_fit,
docs/guidance.md "The slew model, calibrated"). Prints, per follower, the vertical velocity the predictions
over-predict after the horizon (bias and rms), over all predictions and over the returns to upright.

    scripts/slew_calibration.py                              # nominal + 8 seeds, the default grid
    scripts/slew_calibration.py --seeds 16 --grid 11,1,2 --grid 30,1,0.8 --horizon 15
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_common.params import key_value  # noqa: E402

DEFAULT_GRID = [
    (11.0, 1.0, 2.0),  # the slew model before this calibration (fitted on the 8° vehicle's righting)
    (16.0, 1.0, 1.5),
    (22.0, 1.0, 1.0),
    (22.0, 0.7, 1.0),
    (30.0, 1.0, 1.0),
    (30.0, 1.0, 0.8),
    (40.0, 1.0, 0.8),
]


def _grid_point(s: str) -> tuple[float, float, float]:
    try:
        wn, zeta, factor = (float(x) for x in s.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--grid {s!r}: expected WN,ZETA,FACTOR (three numbers)") from exc
    if wn <= 0.0 or zeta <= 0.0 or factor <= 0.0:
        raise argparse.ArgumentTypeError(f"--grid {s!r}: every value must be positive")
    return wn, zeta, factor


def _capture(args):
    from vtvl_bringup.campaign import slew_fit
    from vtvl_bringup.campaign.mission import MissionSpec

    seed, nominal, overrides = args
    return slew_fit.capture(MissionSpec(seed=seed, guidance_overrides=overrides), nominal=nominal)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=8, help="dispersed missions besides the nominal (default 8)")
    ap.add_argument("--grid", type=_grid_point, action="append", metavar="WN,ZETA,FACTOR", help="followers to replay")
    ap.add_argument("--horizon", type=int, default=15, help="ticks each prediction is compared over (default 15)")
    ap.add_argument("--guidance-set", type=key_value, action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--workers", type=int, default=None, help="processes for the flights (default: one per core)")
    a = ap.parse_args(argv)
    if a.horizon < 1:
        ap.error("--horizon must be at least 1")
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm
    from vtvl_guidance.config import GuidanceConfig
    from vtvl_guidance.model import GuidanceModel

    from vtvl_bringup import paths
    from vtvl_bringup.campaign import slew_fit
    from vtvl_bringup.campaign.mission import MissionSpec, _nominal
    from vtvl_common.params import from_flat
    from vtvl_common.vehicle.config import VehicleConfig

    overrides = dict(a.guidance_set)
    try:
        from_flat(GuidanceConfig, {"scheme": "trajectory", **overrides}, source="--guidance-set")
    except ValueError as exc:
        print(f"slew_calibration: {exc}", file=sys.stderr)
        return 2
    jobs = [(0, True, overrides)] + [(s, False, overrides) for s in range(a.seeds)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.workers) as ex:
        caps = list(tqdm(ex.map(_capture, jobs), total=len(jobs), desc="flights", disable=not sys.stderr.isatty()))
    print(
        f"{len(caps)} flights in {time.perf_counter() - t0:.0f} s: "
        + ", ".join(
            f"{'nominal' if nom else s} {c.verdict} ({len(c.calls)} predictions)" for (s, nom, _o), c in zip(jobs, caps)
        )
    )
    spec = MissionSpec(seed=0)
    vehicle = from_flat(VehicleConfig, _nominal(spec), source="nominal vehicle")
    model = GuidanceModel.from_config(vehicle, paths.config_dir())
    grid = a.grid or DEFAULT_GRID
    rows = slew_fit.fit_table(caps, model, grid, a.horizon)
    print(
        f"\nvertical velocity over-predicted after {a.horizon} ticks (m/s; positive: the plans expect more than comes)"
    )
    sel = slew_fit.SELECTIONS
    print("| wn rad/s | zeta | authority factor | " + " | ".join(f"{n}: bias | {n}: rms" for n in sel) + " |")
    print("|---|---|---|" + "---|---|" * len(sel))
    for r in rows:
        cells = " | ".join(f"{r[f'{n}_bias_m_s']:+.4f} | {r[f'{n}_rms_m_s']:.4f}" for n in sel)
        print(f"| {r['wn_rad_s']:g} | {r['zeta']:g} | {r['factor']:g} | {cells} |")
    print("(predictions: " + ", ".join(f"{n} {int(rows[0][f'{n}_n'])}" for n in sel) + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
