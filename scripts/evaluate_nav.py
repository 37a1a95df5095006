#!/usr/bin/env python3
"""Re-run a navigation filter on a recorded bag and score it against /truth/odom.

scripts/evaluate_nav.py BAG [--filter riekf,ekf,inekf,ukf|all|both|module:Class] [--out DIR] [--gnss | --no-gnss]

Prints a markdown metrics table (flight phase = liftoff to touchdown; NEES also on the pad) and writes
PNG plots (errors with ±3σ from P, NEES with its χ² band, attitude error of each filter) and the table to
DIR (default BAG/nav_eval). The filter runs with the NavConfig of the run folder's params.yaml when there is
one. If the bag holds a /nav/odom, the replay is compared with it (the differences should be 0).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.campaign import nav_eval  # noqa: E402
from vtvl_bringup.record import bag as bagmod  # noqa: E402
from vtvl_common.params import ConfigError  # noqa: E402
from vtvl_nav.registry import parse_filters  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="bag directory (or its .mcap file); crash-truncated bags are fine")
    ap.add_argument(
        "--filter", default="both", help="riekf, ekf, inekf, ukf (comma-separated), all, both, or package.module:Class"
    )
    ap.add_argument("--out", default=None, help="output directory (default BAG/nav_eval)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--gnss", dest="gnss", action="store_true", default=None, help="use the recorded GNSS fixes")
    g.add_argument("--no-gnss", dest="gnss", action="store_false", help="ignore the recorded GNSS fixes")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--dpi", type=int, default=110)
    a = ap.parse_args(argv)
    try:
        filters = parse_filters(a.filter)
        bagmod.preflight(a.bag, "evaluate_nav.py")
        res = nav_eval.evaluate_bag(a.bag, filters, gnss=a.gnss)
    except (FileNotFoundError, ValueError, ConfigError) as err:
        print(f"evaluate_nav.py: {err}", file=sys.stderr)
        return 2
    table = nav_eval.metrics_table(res)
    print(table)
    out = _Path(a.out) if a.out else _Path(a.bag) / "nav_eval"
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.md").write_text(table + "\n")
    print(f"\ntable      {out / 'metrics.md'}")
    if not a.no_plots:
        for name, path in nav_eval.plot_evaluation(res, out, dpi=a.dpi).items():
            print(f"{name:14s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
