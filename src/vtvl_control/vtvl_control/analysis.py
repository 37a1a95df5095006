"""Stability margins of the linear designs, evaluated on the loop as it is implemented (ROS-free).

Whatever model a law was designed on (continuous, without the delay, with Padé), it runs at the tick on
the real actuator timing. So the margins are taken on the *exact-delay discrete* Third Model at the
paper's mean operating point (:func:`vtvl_control.models.discretize_delayed`: the gimbal command of tick k
acts over tick k+3, the wheel's half a tick late) with the law's static feedback ``u = −K z``, ``z`` the
plant states and the command history. The loop is broken at the pitch input ``u_x`` with the other channels
closed: gain-increase and gain-reduction margins (bisection on the closed-loop eigenvalues: the vehicle
is open-loop unstable, so the loop is stable in a gain interval), phase margin and gain-crossover frequency
(python-control ``stability_margins``) and the delay margin ``PM / ω_c``. Laws with dynamic compensators
(the Padé observer, MPC, NMPC) have no static ``K``: their margins are not reported.
"""

from __future__ import annotations

import numpy as np

from .design import VehicleDesign
from .lqr import LqrLaw
from .margins import margins, stable
from .models import ATT, attitude_model, delays_of, discretize_delayed
from .pid import PidLaw

__all__ = ["static_gain", "input_margins"]


def static_gain(law, n_z: int, n_plant: int) -> np.ndarray | None:
    """``K`` (3 × n_z) of a law on ``z = [x (9), u_{k-1}, u_{k-2}, u_{k-3}]``, or None when it is dynamic."""
    K = np.zeros((3, n_z))
    if isinstance(law, LqrLaw):
        v = law.variant
        if v.velocity or (v.delay and not v.discrete):
            return None
        Kl = law.gain.K
        if v.delay:  # discrete exact-delay design: the same history layout
            K[:, : Kl.shape[1]] = Kl
        else:
            K[:, :n_plant] = Kl
        return K
    if isinstance(law, PidLaw):
        g = law.gains
        for ax in (0, 1):
            K[ax, ATT.IE.start + ax] = g.ki
            K[ax, ATT.E.start + ax] = g.kp
            K[ax, ATT.W.start + ax] = g.kd
        K[2, ATT.W.start + 2] = law.cfg.roll_rate_gain
        return K
    return None


def input_margins(law, design: VehicleDesign) -> dict[str, float] | None:
    """Margins at ``u_x`` of the implemented loop (module docstring), or None for a dynamic law."""
    dp = design.mean_point()
    sys = attitude_model(dp)
    dd = discretize_delayed(sys, design.tick_s, delays_of(design.vehicle).discrete_ticks)
    A, B = dd.Ad, dd.Bd
    K = static_gain(law, A.shape[0], dd.n_plant)
    if K is None:
        return None
    term = getattr(law, "error_term", None) or getattr(getattr(law, "cfg", None), "error_term", "qv")
    if term == "roll_free":
        # the roll-free error has no roll component: the roll angle and its integral are never fed back
        # (their columns of K multiply zeros in the implementation) and are not coupled into pitch or yaw
        # at the operating point, so they are left out (they would show as the marginal modes z = 1)
        keep = [i for i in range(A.shape[0]) if i not in (ATT.IE.start + 2, ATT.E.start + 2)]
        A, B, K = A[np.ix_(keep, keep)], B[keep], K[:, keep]
    if not stable(A - B @ K, design.tick_s):
        return margins(A, B[:, [0]], K[[0], :] * 0.0 + K[[0], :], design.tick_s) | {"stable": 0.0}
    Ao = A - B[:, 1:] @ K[1:, :]  # the other channels closed
    return margins(Ao, B[:, [0]], K[[0], :], design.tick_s)
