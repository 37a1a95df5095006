#!/usr/bin/env python3
"""Repair a bag cut short by a crash (or by a copy that stopped): rewrite it from its readable part.

scripts/repair_bag.py BAG [--keep-original]

Keeps every message of every complete chunk, in file order, and writes a new MCAP with summary and footer and a new
metadata.yaml, so that rosbags and `ros2 bag` open it. A bag that is already whole is left alone. With
--keep-original the damaged MCAP is kept beside it as <name>.mcap.orig. Prints what was readable and what was lost.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.record import bag as bagmod  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="bag directory (or its .mcap file)")
    ap.add_argument("--keep-original", action="store_true", help="keep the damaged MCAP as <name>.mcap.orig")
    a = ap.parse_args(argv)
    try:
        info, problem = bagmod.check(a.bag)
    except (FileNotFoundError, ValueError) as err:
        print(f"repair_bag.py: {err}", file=sys.stderr)
        return 2
    if problem is None:
        print(
            f"repair_bag.py: {bagmod.mcap_file(a.bag)} is whole ({sum(info.counts.values())} messages): nothing to do"
        )
        return 0
    print(f"repair_bag.py: {problem}", file=sys.stderr)
    if sum(info.counts.values()) == 0:
        print("repair_bag.py: nothing readable to keep; the bag is left as it is", file=sys.stderr)
        return 2
    counts = bagmod.repair(a.bag, keep_original=a.keep_original)
    print(f"repaired: {sum(counts.values())} messages on {len(counts)} topics kept in {bagmod.mcap_file(a.bag)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
