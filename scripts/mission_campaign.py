#!/usr/bin/env python3
"""The landing campaign: dispersed whole missions (pad to rest) with the estimator, guidance and a controller in the
loop, in process (vtvl_bringup.campaign.mission, docs/guidance.md).

    scripts/mission_campaign.py --runs 100 --out results/mission                  # RIEKF, trajectory guidance
    scripts/mission_campaign.py --guidance ignition --runs 100 --out results/mission_ignition
    scripts/mission_campaign.py --runs 20 --sweep-runs 20 --out results/sweep     # + success against motor scatter
    scripts/mission_campaign.py --set airframe.dry_mass_kg=0.9 --runs 50          # a vehicle trade point
    scripts/mission_campaign.py --control-set lqr.gimbal_scale=0.5 --runs 50      # a control law's settings
    scripts/mission_campaign.py --guidance-set trajectory.aim_height_m=0.02 --compare results/mission --out results/aim
                                                              # paired: the seeds gained and lost against a reference

Writes summary.json (runs, landed, success_rate, contact speed p50/p95, contact tilt p95, miss p50/p95,
touchdown_before_burnout, verdict counts, guidance solve times, and the sweep), runs.json, failures.md (each
failure with its dispersions and the run_sil.py command that reproduces it; landed by the 1-D surplus and by the
landing motor's drawn impulse, with the window of motors that landed), the plots, and with --compare comparison.md,
into --out.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.campaign import mission  # noqa: E402
from vtvl_common.params import key_value  # noqa: E402
from vtvl_nav.registry import FILTERS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=100, help="dispersed missions (default 100)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--nav", choices=("truth", *FILTERS), default="riekf", help="estimator in the loop")
    ap.add_argument("--controller", default="lqr_d_td", help="control law (run_sil.py --list-controllers)")
    ap.add_argument("--guidance", choices=("trajectory", "ignition"), default="trajectory")
    ap.add_argument("--set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="nominal vehicle")
    ap.add_argument("--guidance-set", type=key_value, action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument(
        "--control-set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="control law settings"
    )
    ap.add_argument("--impulse-sigma", type=float, default=0.02, help="motor impulse scatter σ (default 0.02)")
    ap.add_argument("--wind-max", type=float, default=3.0, help="largest steady wind, m/s (default 3)")
    ap.add_argument(
        "--sweep-runs", type=int, default=0, help="runs per impulse scatter of the sweep 0-5 %% (default 0: none)"
    )
    ap.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    ap.add_argument("--scheduler", help="Dask scheduler address, or 'local' for a local cluster")
    ap.add_argument("--out", type=Path, default=Path("results/mission"), help="output folder")
    ap.add_argument(
        "--compare",
        type=Path,
        metavar="DIR",
        help="a reference campaign's --out folder: the seeds gained and lost against it (comparison.md)",
    )
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    reference = None
    if a.compare is not None:
        try:
            reference = mission.load_runs(a.compare)  # before any flight: a wrong folder fails at once
        except ValueError as exc:
            print(f"mission_campaign: --compare: {exc}", file=sys.stderr)
            return 2
    disp = mission.MissionDispersions(impulse_sigma=a.impulse_sigma, wind_max_m_s=a.wind_max)
    try:
        res = mission.run_mission_campaign(
            a.runs,
            nav=a.nav,
            controller=a.controller,
            guidance=a.guidance,
            dispersions=disp,
            vehicle_overrides=dict(a.set),
            guidance_overrides=dict(a.guidance_set),
            control_overrides=dict(a.control_set),
            sweep=mission.SCATTER_SWEEP if a.sweep_runs > 0 else (),
            sweep_runs=a.sweep_runs,
            workers=a.workers,
            scheduler=a.scheduler,
            progress=not a.quiet and sys.stderr.isatty(),
            first_seed=a.first_seed,
        )
    except ValueError as exc:
        print(f"mission_campaign: {exc}", file=sys.stderr)
        return 2
    files = mission.write_outputs(res, a.out, plots=not a.no_plots)
    s = json.loads(files["summary"].read_text())
    keys = ("runs", "landed", "success_rate", "contact_speed_p50_m_s", "contact_speed_p95_m_s", "contact_tilt_p95_deg")
    keys += ("miss_p50_m", "miss_p95_m", "touchdown_before_burnout", "verdicts", "solve_ms_p50", "solve_ms_p99")
    for k in keys:
        print(f"{k}: {s[k]}")
    if reference is not None:
        try:
            cmp = mission.compare_runs(reference, res["runs"])
        except ValueError as exc:
            print(f"mission_campaign: --compare {a.compare}: {exc}", file=sys.stderr)
            return 2
        files["comparison"] = Path(a.out) / "comparison.md"
        files["comparison"].write_text(mission.comparison_markdown(cmp, str(a.compare)))
        print(
            f"against {a.compare}: {cmp['landed']} landed against {cmp['landed_reference']} on {cmp['seeds']} seeds; "
            f"gained {[x['seed'] for x in cmp['gained']]}, lost {[x['seed'] for x in cmp['lost']]}"
        )
    print(f"written: {', '.join(str(p) for p in files.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
