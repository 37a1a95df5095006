#!/usr/bin/env python3
"""Turn a bag into PNG plots (overview + one per quantity).

scripts/plot.py BAG [--out DIR]      (default DIR = BAG/plots)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.record import bag as bagmod  # noqa: E402
from vtvl_bringup.report.plot import plot_bag  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="bag directory (or its .mcap file); crash-truncated bags are fine")
    ap.add_argument("--out", default=None, help="output directory (default BAG/plots)")
    ap.add_argument("--dpi", type=int, default=110)
    a = ap.parse_args(argv)
    try:
        bagmod.preflight(a.bag, "plot.py")
        paths = plot_bag(a.bag, a.out, dpi=a.dpi)
    except (FileNotFoundError, ValueError) as err:
        print(f"plot.py: {err}", file=sys.stderr)
        return 2
    for name, path in paths.items():
        print(f"{name:10s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
