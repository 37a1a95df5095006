"""How a flight ends, in words every report uses (plant events, summaries, campaigns, plots).

The plant (``vtvl_sim``) emits, after liftoff:

* ``touchdown`` — the first contact of the vehicle (a foot, or the airframe) with the ground, located inside the
  physics step; its values carry the contact speed, tilt and the thrust still burning. It does *not* end the flight:
  the legs are spring-dampers, so the vehicle can bounce, lift off again under thrust, slide or tip over.
* ``relift`` — after first contact, every foot is ``legs.relift_height_m`` above the ground again.
* ``airframe_strike`` — a part of the airframe other than the feet touches the ground (ends the flight).
* ``flight_end`` — the last event of every flight, with ``values["verdict"]`` one of :data:`VERDICTS` and
  ``values["reason"]`` one of :data:`END_REASONS`.

Readers of a flight's end (nav nodes, evaluators, campaigns) stop at :data:`END_EVENT`, never at ``touchdown``.
"""

from __future__ import annotations

__all__ = [
    "END_EVENT",
    "END_REASONS",
    "VERDICTS",
    "LANDED",
    "HARD",
    "TIPPED",
    "RELIFTED",
    "CRASHED",
    "TIMEOUT",
    "decide",
]

#: name of the event that ends every flight
END_EVENT = "flight_end"

#: why the flight ended: at rest on the ground with the motors out, the airframe struck the ground, or max_time_s
END_REASONS = ("rest", "strike", "timeout")

LANDED = "landed"  #: at rest upright on its legs, first contact within the legs' speed and tilt limits, no re-liftoff
HARD = "hard"  #: at rest upright on its legs, but first contact above the speed or tilt limit
TIPPED = "tipped"  #: came down on its legs within limits, then the airframe struck the ground (fell over)
RELIFTED = "relifted"  #: at rest on its legs after lifting off again (thrust still burning at contact)
CRASHED = "crashed"  #: the airframe struck the ground first, or after a first contact above the limits
TIMEOUT = "timeout"  #: not at rest on the ground by max_time_s

VERDICTS = (LANDED, HARD, TIPPED, RELIFTED, CRASHED, TIMEOUT)


def decide(
    reason: str,
    *,
    first_contact_by_legs: bool,
    contact_speed_m_s: float | None,
    contact_tilt_rad: float | None,
    relifts: int,
    final_tilt_rad: float,
    speed_limit_m_s: float,
    tilt_limit_rad: float,
) -> str:
    """The verdict of a flight from how it ended and its first contact.

    Parameters
    ----------
    reason : str
        One of :data:`END_REASONS`.
    first_contact_by_legs : bool
        The first contact with the ground was a foot (not the airframe).
    contact_speed_m_s, contact_tilt_rad : float or None
        CG speed and tilt at first contact (None: no contact).
    relifts : int
        Re-liftoffs after first contact.
    final_tilt_rad : float
        Tilt when the flight ended.
    speed_limit_m_s, tilt_limit_rad : float
        The legs' limits (``legs.touchdown_speed_limit_m_s``, ``legs.touchdown_tilt_limit_rad``).
    """
    if reason not in END_REASONS:
        raise ValueError(f"unknown end reason {reason!r}; expected one of {END_REASONS}")
    if reason == "timeout":
        return TIMEOUT
    within = (
        contact_speed_m_s is not None
        and contact_tilt_rad is not None
        and contact_speed_m_s <= speed_limit_m_s
        and contact_tilt_rad <= tilt_limit_rad
    )
    if reason == "strike":
        return TIPPED if (first_contact_by_legs and within) else CRASHED
    # at rest on the ground
    if final_tilt_rad > tilt_limit_rad:
        return TIPPED
    if relifts > 0:
        return RELIFTED
    return LANDED if (first_contact_by_legs and within) else HARD
