"""Flight phases, decided from the navigation estimate and the accelerometer (never from truth or sim events).

``PAD -> ASCENT -> COAST -> DESCENT -> LANDING_BURN -> TOUCHDOWN``, and ``ABORT`` from any airborne phase when the
estimate is invalid or degraded for ``phases.abort_invalid_s`` (or when guidance says a landing is no longer
possible: :meth:`PhaseMachine.abort`, the landing motor fired and not lit — undone by :meth:`PhaseMachine.resume_burn`
if it lights after all, a motor later than the timeout):

* ASCENT: the specific force exceeds ``liftoff_accel_g`` for ``samples`` IMU samples (the ascent motor lifts it).
* COAST: after ``min_ascent_s`` of ascent, the specific force stays below ``burnout_accel_g`` (thrust gone; drag
  and lift alone give well under 1 g going up).
* DESCENT: the estimated vertical velocity turns negative (past apogee).
* LANDING_BURN: guidance has fired the landing motor (its own decision).
* TOUCHDOWN: after the landing burn, the accelerometer sees an impact above ``touchdown_accel_g``, or the estimate
  is at rest (speed below ``touchdown_speed_m_s``) within 0.5 m of the ground with the motor burnt out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtvl_common.earth import G0_M_S2

from .config import PhaseConfig

__all__ = ["PHASES", "PhaseMachine"]

PHASES = ("PAD", "ASCENT", "COAST", "DESCENT", "LANDING_BURN", "TOUCHDOWN", "ABORT")


@dataclass
class _Counter:
    n: int = 0

    def feed(self, cond: bool) -> int:
        self.n = self.n + 1 if cond else 0
        return self.n


class PhaseMachine:
    """The phase of the flight, tick by tick (module docstring)."""

    def __init__(self, cfg: PhaseConfig):
        self.cfg = cfg
        self.phase = "PAD"
        self.t_changed_s = 0.0
        self.history: list[tuple[float, str]] = [(0.0, "PAD")]
        self._lift = _Counter()
        self._out = _Counter()
        self._impact = _Counter()
        self._t_liftoff: float | None = None
        self._invalid_since: float | None = None
        self.fired = False
        self.t_burnout_s = math.inf
        self._called_abort = False  # the ABORT is guidance's call (abort()), not an invalid estimate's

    def _go(self, t: float, phase: str) -> None:
        if phase != self.phase:
            self.phase = phase
            self.t_changed_s = t
            self.history.append((t, phase))

    def abort(self, t_s: float) -> None:
        """ABORT now (guidance knows a landing is no longer possible); it stays."""
        if self.phase not in ("PAD", "TOUCHDOWN", "ABORT"):
            self._go(t_s, "ABORT")
            self._called_abort = True

    def resume_burn(self, t_s: float) -> bool:
        """Back to LANDING_BURN from an ABORT guidance called (the motor it declared failed has lit: a late one);
        an ABORT for an invalid estimate stays. Returns whether the phase changed."""
        if self.phase == "ABORT" and self._called_abort and self.fired:
            self._called_abort = False
            self._go(t_s, "LANDING_BURN")
            return True
        return False

    def step(
        self, t_s: float, accel_samples: list[np.ndarray], v_n: np.ndarray, valid: bool, feet_height_m: float = 0.0
    ) -> str:
        """Advance with tick ``t_s``'s accelerometer samples (body, m/s²), the velocity estimate and the estimated
        height of the feet; returns the phase."""
        c = self.cfg
        g = G0_M_S2
        if self.phase in ("TOUCHDOWN",):
            return self.phase
        airborne = self.phase not in ("PAD",)
        if airborne and not valid:
            if self._invalid_since is None:
                self._invalid_since = t_s
            if t_s - self._invalid_since >= c.abort_invalid_s - 1e-9:
                self._go(t_s, "ABORT")
                self._called_abort = False
        else:
            self._invalid_since = None
        if self.phase == "ABORT":
            return self.phase
        for f in accel_samples:
            fg = float(np.linalg.norm(f)) / g
            if self.phase == "PAD":
                if self._lift.feed(fg > c.liftoff_accel_g) >= c.samples:
                    self._t_liftoff = t_s
                    self._go(t_s, "ASCENT")
            elif self.phase == "ASCENT":
                early = self._t_liftoff is not None and t_s - self._t_liftoff < c.min_ascent_s
                if self._out.feed(fg < c.burnout_accel_g and not early) >= c.samples:
                    self._go(t_s, "COAST")
            elif self.phase == "LANDING_BURN" and t_s > self.t_burnout_s:
                if self._impact.feed(fg > c.touchdown_accel_g) >= 1:
                    self._go(t_s, "TOUCHDOWN")
        if self.phase == "COAST" and valid and float(v_n[2]) < 0.0:
            self._go(t_s, "DESCENT")
        if self.fired and self.phase in ("ASCENT", "COAST", "DESCENT"):
            self._go(t_s, "LANDING_BURN")
        if (
            self.phase == "LANDING_BURN"
            and t_s > self.t_burnout_s
            and valid
            and float(np.linalg.norm(v_n)) < c.touchdown_speed_m_s
            and feet_height_m < 0.5
        ):
            self._go(t_s, "TOUCHDOWN")
        return self.phase
