"""``vtvl_nav_inekf``: the right-invariant EKF on SE2(3) (issue 8) as the navigation node."""

from __future__ import annotations

from vtvl_nav.inekf import InEKF
from vtvl_nav.nodes.common import run


def main(args: list[str] | None = None) -> None:
    run("vtvl_nav", "inekf", InEKF, args)


if __name__ == "__main__":
    main()
