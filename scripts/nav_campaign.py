#!/usr/bin/env python3
"""Monte Carlo navigation campaign on the in-process plant (no DDS): accuracy and NEES consistency per filter.

scripts/nav_campaign.py [--runs N | --seed-list S ...] [--first-seed S] [--scenario NAME ...]
                        [--filter riekf,ekf,inekf,ukf|all|both] [--workers N | --scheduler ADDRESS|local]
                        [--set key=value ...] [--out DIR] [--no-series]

Scenarios: default, default+gnss, excited, excited+gnss (default: all four). Each seed flies the vehicle
(config/vehicle.yaml plus the scenario's and --set overrides, e.g. --set wind.speed_m_s=2), builds the ticks
the navigation node would, runs each filter and scores it over the flight phase. Runs go to a process pool
(--workers, default: all cores) or to a Dask distributed cluster (--scheduler tcp://host:8786, or 'local').
Writes DIR/campaign.json (every run and the aggregate) and DIR/campaign.md, and prints the table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()


from vtvl_bringup.campaign import nav as campaign  # noqa: E402
from vtvl_common.params import key_value  # noqa: E402
from vtvl_nav.registry import parse_filters  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    s = ap.add_mutually_exclusive_group()
    s.add_argument("--runs", "--seeds", dest="seeds", type=int, default=50, help="number of runs (seeds; default 50)")
    s.add_argument("--seed-list", type=int, nargs="+", default=None)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--scenario", nargs="+", default=list(campaign.SCENARIOS), choices=list(campaign.SCENARIOS))
    ap.add_argument(
        "--filter", default="both", help="riekf, ekf, inekf, ukf (comma-separated), all, both, or package.module:Class"
    )
    w = ap.add_mutually_exclusive_group()
    w.add_argument("--workers", type=int, default=None, help="process-pool size (0: run in this process)")
    w.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'local' for a local cluster")
    ap.add_argument("--set", type=key_value, action="append", default=[], metavar="KEY=VALUE", help="vehicle override")
    ap.add_argument("--out", default=None, help="output directory (default runs/nav_campaign-<time>)")
    ap.add_argument("--no-series", action="store_true", help="do not store per-tick NEES series in the JSON")
    a = ap.parse_args(argv)
    seeds = a.seed_list if a.seed_list is not None else list(range(a.first_seed, a.first_seed + a.seeds))
    extra = dict(a.set)
    scenarios = [campaign.scenario(n, extra) for n in a.scenario]
    try:
        filters = parse_filters(a.filter)
        for sc in scenarios:
            campaign.vehicle_for(sc)  # validate overrides before starting any worker
    except Exception as err:
        print(f"nav_campaign.py: {err}", file=sys.stderr)
        return 2
    res = campaign.run_campaign(scenarios, seeds, filters, workers=a.workers, scheduler=a.scheduler)
    if a.no_series:
        for r in res["runs"]:
            for item in r["filters"].values():
                item.pop("series", None)
    out = _Path(a.out) if a.out else _Path("runs") / time.strftime("nav_campaign-%Y%m%d-%H%M%S")
    paths = campaign.write_results(res, out)
    print(campaign.campaign_table(res))
    print(f"\njson     {paths['json']}\nmarkdown {paths['markdown']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
