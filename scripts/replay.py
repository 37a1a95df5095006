#!/usr/bin/env python3
"""Replay a recorded bag onto the current ROS domain (raw bytes, with /clock).

    scripts/replay.py BAG [--rate R | --fast] [--topics T ...] [--no-clock] [--delay S]

Nodes that should consume the replay run with use_sim_time:=true on the same ROS_DOMAIN_ID.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path as _Path

sys.path.insert(0, str(_Path(__file__).resolve().parent))
import _venv

_venv.ensure()

from vtvl_bringup.record import bag as bagmod  # noqa: E402
from vtvl_bringup.record import player_node  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="bag directory (or its .mcap file)")
    speed = ap.add_mutually_exclusive_group()
    speed.add_argument("--rate", type=float, default=1.0, help="speed relative to recorded sim time (default 1)")
    speed.add_argument("--fast", action="store_true", help="as fast as possible")
    ap.add_argument("--topics", nargs="+", default=[], metavar="T", help="play only these topics")
    ap.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    ap.add_argument("--delay", type=float, default=1.0, help="wall seconds for discovery before the first message")
    ap.add_argument(
        "--wait-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="first wait (up to 30 s) until every played topic has N matched subscribers",
    )
    a = ap.parse_args(argv)
    if not a.fast and not a.rate > 0:
        ap.error("--rate must be > 0 (use --fast for as fast as possible)")
    try:
        bagmod.preflight(a.bag, "replay.py")
    except (FileNotFoundError, ValueError) as err:
        print(f"replay.py: {err}", file=sys.stderr)
        return 2
    ros_args = [
        "replay",
        "--ros-args",
        "-p", f"bag_path:={a.bag}",
        "-p", f"rate:={0.0 if a.fast else a.rate}",
        "-p", f"clock:={'false' if a.no_clock else 'true'}",
        "-p", f"start_delay_s:={a.delay}",
        "-p", f"wait_subscribers:={a.wait_subscribers}",
    ]  # fmt: skip
    if a.topics:
        ros_args += ["-p", "topics:=[" + ",".join(a.topics) + "]"]
    return player_node.main(ros_args)


if __name__ == "__main__":
    sys.exit(main())
