"""``vtvl_nav_ukf``: the unscented Kalman filter baseline on filterpy (issue 8) as the navigation node."""

from __future__ import annotations

from vtvl_nav.nodes.common import run
from vtvl_nav.ukf import UKF


def main(args: list[str] | None = None) -> None:
    run("vtvl_nav", "ukf", UKF, args)


if __name__ == "__main__":
    main()
