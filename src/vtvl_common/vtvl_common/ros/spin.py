"""The body of every message-driven node's ``main``: init, spin, clean shutdown, exit status."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from vtvl_common.params import ConfigError

EXIT_CONFIG = 2


def spin_node(make_node: Callable[[], Node], name: str, args: list[str] | None = None) -> None:
    """Create the node and spin it until Ctrl-C / SIGTERM / shutdown; a ConfigError exits with status 2."""
    rclpy.init(args=args)
    rc = 0
    try:
        rclpy.spin(make_node())
    except ConfigError as exc:
        print(f"{name}: configuration error: {exc}", file=sys.stderr)
        rc = EXIT_CONFIG
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()
    sys.exit(rc)


def init_with_stop_flag(args: list[str] | None = None) -> Callable[[], bool]:
    """``rclpy.init`` without rclpy's own signal handlers; SIGINT/SIGTERM only raise a flag, so a node that
    must finish its work (close a bag, drain) can stop cleanly. Returns ``should_stop()``."""
    import signal

    from rclpy.signals import SignalHandlerOptions

    stop: list[int] = []
    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    return lambda: bool(stop)
