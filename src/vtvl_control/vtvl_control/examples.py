"""A control law written against the plug-in interface, as a user would write one (ROS-free).

Fly it with ``./scripts/run_sil.py --controller vtvl_control.examples:PdLaw --nav truth``: the node
``vtvl_control_plugin`` imports ``module:Class`` and builds ``Class(design, cfg)``; the in-process runner
does the same (``ClosedLoop(vehicle, nav, "vtvl_control.examples:PdLaw")``). The loop around it supplies
the limits, the safe command and the fallback, as for the built-in laws.
"""

from __future__ import annotations

import numpy as np

from .config import ControlConfig
from .design import VehicleDesign
from .errors import error_vector
from .interface import Context, NavInput, Setpoint

__all__ = ["PdLaw"]


class PdLaw:
    """Proportional-derivative on the roll-free attitude error with gains scaled by the moment of inertia:
    ``u = −I (ω_n² · 2 e + 2 ζ ω_n ω)`` per tilt axis (a second-order response of ``ω_n`` and ``ζ`` for an
    inertia-only plant), a roll-rate damper on the wheel. Deliberately naive: it ignores the delay and the
    aerodynamics, and shows what they cost."""

    name = "pd_example"

    def __init__(self, design: VehicleDesign, cfg: ControlConfig, wn_rad_s: float = 6.0, zeta: float = 0.8):
        self.inertia = design.mean_point().inertia_t_kg_m2
        self.wn, self.zeta = wn_rad_s, zeta

    def reset(self) -> None:
        pass

    def step(self, nav: NavInput, sp: Setpoint, ctx: Context) -> np.ndarray:
        e = error_vector(nav.q_nb, sp.q_nd, "roll_free")
        w = np.asarray(nav.omega_b, dtype=float)
        u = -ctx.dp.inertia_t_kg_m2 * (self.wn**2 * 2.0 * e + 2.0 * self.zeta * self.wn * w)
        u[2] = -0.005 * w[2]
        return u

    def applied(self, u: np.ndarray, ctx: Context, saturated: bool) -> None:
        pass
