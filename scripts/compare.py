#!/usr/bin/env python3
"""Compare controllers over the ascent burn, as the paper's §7.5 — on our plant, with the true state or the
RIEKF in the loop, with seeded dispersions and a wind sweep (vtvl_bringup.campaign.compare, docs/control.md).

    scripts/compare.py --runs 100 --out results/compare            # every controller, true state
    scripts/compare.py --nav riekf --controllers lqr_d_td,pid_d_td,mpc_d_td,nmpc --out results/riekf
    scripts/compare.py --scenario upside_down --runs 20 --out results/upside_down
    scripts/compare.py --scheduler local --runs 10                 # on a Dask cluster (or tcp://host:8786)

Writes tables.md, attitude.csv, velocity.csv, controllers.csv, summary.json, results.json and the plots
tilt_histories.png, distributions.png into --out.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.campaign import compare  # noqa: E402
from vtvl_nav.registry import FILTERS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from vtvl_control.registry import CONTROLLERS

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=100, help="runs per controller (default 100)")
    ap.add_argument("--controllers", default="all", help="comma-separated names, or 'all' (default)")
    ap.add_argument("--nav", choices=("truth", *FILTERS), default="truth", help="estimator in the loop")
    ap.add_argument("--scenario", choices=compare.SCENARIOS, default="dispersed")
    ap.add_argument("--sweep-runs", type=int, default=3, help="runs per wind speed of the sweep (0: no sweep)")
    ap.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    ap.add_argument("--scheduler", help="Dask scheduler address, or 'local' for a local cluster")
    ap.add_argument("--out", type=Path, default=Path("results/compare"), help="output folder")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    names = list(CONTROLLERS) if a.controllers == "all" else [c.strip() for c in a.controllers.split(",") if c]
    try:
        res = compare.run_compare(
            names,
            a.runs,
            nav=a.nav,
            scenario=a.scenario,
            sweep_runs=a.sweep_runs,
            workers=a.workers,
            scheduler=a.scheduler,
            progress=not a.quiet and sys.stderr.isatty(),
        )
    except ValueError as exc:
        print(f"compare: {exc}", file=sys.stderr)
        return 2
    files = compare.write_outputs(res, a.out, plots=not a.no_plots)
    print(files["tables_md"].read_text())
    print(f"\nwritten: {', '.join(str(p) for p in files.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
