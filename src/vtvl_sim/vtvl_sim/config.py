"""Run-time configuration of the sim node (lockstep, faults, outputs).

The vehicle schema (:class:`~vtvl_common.vehicle.config.VehicleConfig`) lives in ``vtvl_common.vehicle``,
shared with the design models of guidance and control.
"""

from __future__ import annotations

from dataclasses import dataclass

from vtvl_common.params import spec

__all__ = ["SimRunConfig"]


@dataclass(frozen=True)
class SimRunConfig:
    """Run-time parameters of the sim node (lockstep, faults, outputs); not part of the vehicle."""

    seed: int = spec(0, "-", 0, 2**31 - 1, "run seed: sensor noise, turbulence and turn-on biases")
    config_dir: str = spec("", "", doc="folder against which relative motor paths are resolved ('' = working dir)")
    lockstep_inputs: str = spec(
        "", "", doc="comma-separated topics awaited every tick, e.g. '/control/cmd,/guidance/motor'"
    )
    lockstep_timeout_s: float = spec(2.0, "s", 0.001, 600.0, "wall-clock wait for a tick's inputs before it is a fault")
    first_tick_timeout_s: float = spec(
        10.0, "s", 0.001, 600.0, "the wait for tick 0's inputs (start-up grace; then lockstep_timeout_s)"
    )
    on_timeout: str = spec("continue", "", doc="after a lockstep timeout", choices=("continue", "abort"))
    recorder_window_ticks: int = spec(
        0, "-", 0, 100000, "max ticks the sim may run ahead of /recorder/progress (0: no recorder)"
    )
    recorder_timeout_s: float = spec(10.0, "s", 0.1, 600.0, "wall-clock wait for the recorder before it is a fault")
    wait_subscribers: str = spec("", "", doc="'topic=count,...' subscribers that must be matched before tick 0")
    start_timeout_s: float = spec(60.0, "s", 0.1, 600.0, "wall-clock wait for the graph to connect before tick 0")
    realtime: bool = spec(False, "", doc="free-running mode: ticks paced by the wall clock, inputs not awaited")
    summary_path: str = spec("", "", doc="write the flight summary JSON here at the end ('' = don't)")
    progress_interval_s: float = spec(1.0, "s", 0.0, 3600.0, "sim-time interval of PROGRESS lines on stdout (0: none)")
    faults: str = spec(
        "", "", doc="injected faults, ';'-separated TARGET:KIND[=SIZE]@START[+DURATION] (docs/faults.md)"
    )
