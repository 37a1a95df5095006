"""``vtvl_nav_riekf``: the right-invariant EKF of paper §6.4 as the navigation node."""

from __future__ import annotations

from vtvl_nav.nodes.common import run
from vtvl_nav.riekf import RIEKF


def main(args: list[str] | None = None) -> None:
    run("vtvl_nav", "riekf", RIEKF, args)


if __name__ == "__main__":
    main()
