"""``vtvl_nav_ekf``: the quaternion EKF baseline of paper §6.3 as the navigation node."""

from __future__ import annotations

from vtvl_nav.ekf import QuaternionEKF
from vtvl_nav.nodes.common import run


def main(args: list[str] | None = None) -> None:
    run("vtvl_nav", "ekf", QuaternionEKF, args)


if __name__ == "__main__":
    main()
