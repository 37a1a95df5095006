"""Open-loop commander (ROS-free): a fixed moment-command profile and an optional timed landing-motor
fire. Used for uncontrolled demonstration flights and by the lockstep tests; the same object runs in the
``vtvl_open_loop`` node and in the in-process runner."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtvl_common.params import spec


@dataclass(frozen=True)
class OpenLoopConfig:
    """Command profile u(t) = amplitude * (1 if frequency == 0 else sin(2 pi f t)), body axes."""

    moment_amplitude_nm: tuple = spec((0.0, 0.0, 0.0), "N*m", -10.0, 10.0, "moment command amplitude [u_x, u_y, u_z]")
    moment_frequency_hz: float = spec(0.0, "Hz", 0.0, 100.0, "0: constant command; else a sine of this frequency")
    moment_start_s: float = spec(0.0, "s", 0.0, 1e4, "command is zero before this sim time")
    fire_landing_at_s: float = spec(-1.0, "s", -1.0, 1e4, "sim time to fire the landing motor (negative: never)")
    # fault injection for tests and demonstrations (node only; the core ignores them)
    processing_delay_s: float = spec(
        0.0, "s", 0.0, 10.0, "wall-clock delay before each reply (a deliberately slow node)"
    )
    silent_after_s: float = spec(-1.0, "s", -1.0, 1e4, "stop replying after this sim time (negative: never)")
    silent_until_s: float = spec(-1.0, "s", -1.0, 1e4, "resume replying at this sim time (negative: stay silent)")
    exit_after_s: float = spec(
        -1.0, "s", -1.0, 1e4, "exit with status 1 at this sim time, like a crash (negative: never)"
    )


class OpenLoopCommander:
    """``step(t_s) -> (moment_b_nm, fire_landing)``."""

    def __init__(self, cfg: OpenLoopConfig):
        self.cfg = cfg
        self._amp = np.asarray(cfg.moment_amplitude_nm, dtype=float)

    def step(self, t_s: float) -> tuple[np.ndarray, bool]:
        c = self.cfg
        if t_s < c.moment_start_s:
            u = np.zeros(3)
        elif c.moment_frequency_hz == 0.0:
            u = self._amp.copy()
        else:
            u = self._amp * math.sin(2.0 * math.pi * c.moment_frequency_hz * (t_s - c.moment_start_s))
        fire = c.fire_landing_at_s >= 0.0 and t_s >= c.fire_landing_at_s
        return u, fire
