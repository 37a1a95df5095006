"""Fault specifications: the grammar of ``run_sil.py --fault SPEC`` and of the run config's ``faults:`` list (ROS-free).

``SPEC = TARGET:KIND[=SIZE]@START[+DURATION]``

* ``TARGET``: a sensor (``gyro``, ``accel``, ``baro``, ``gnss``, ``range``, or one axis: ``gyro.x``, ``accel.z``), an
  actuator (``gimbal``, ``wheel``), the landing motor (``landing_motor``) or a node (``nav``, ``guidance``,
  ``control``). :data:`KINDS` lists the kinds each target takes, with the meaning and default of ``SIZE``.
* ``START``: a sim time in seconds (``3.2``) or a flight event with an optional offset (``apogee+0.5``; events:
  :data:`EVENTS`). For an event start the *first* ``+number`` is its offset: a duration then follows as a second one
  (``apogee+0.5+1.0``: from 0.5 s after apogee for 1 s; ``apogee+0+2``). The offset cannot be negative: the sim
  learns of an event when it happens (to act before the landing ignition, start at ``landing_fire_command``).
* ``DURATION``: seconds the fault lasts (default: to the end of the flight).

Examples: ``baro:stuck@apogee+0.5``, ``gyro.z:bias=0.05@3.0+2.0``, ``landing_motor:weak=0.9@0``,
``gimbal:stuck@landing_ignition``, ``nav:nan@6.5+0.2``. A malformed spec raises :class:`FaultSpecError` naming
the spec and what is wrong (the start script exits 2 with it before anything starts).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = [
    "EVENTS",
    "KINDS",
    "SENSORS",
    "AXES",
    "FaultSpec",
    "FaultSpecError",
    "parse_fault",
    "parse_faults",
    "describe_kinds",
    "NODES",
    "NodeFaults",
    "node_faults_param",
]

#: flight events a fault can start at (the plant's :class:`~vtvl_sim.plant.Event` names)
EVENTS = (
    "liftoff",
    "ascent_ignition",
    "ascent_burnout",
    "apogee",
    "landing_fire_command",
    "landing_ignition",
    "landing_burnout",
    "touchdown",
)

SENSORS = ("gyro", "accel", "baro", "gnss", "range")
AXES = ("x", "y", "z")

_SENSOR_KINDS = {
    "off": (None, "no messages"),
    "stuck": (None, "the last value before the fault, repeated (fresh stamps)"),
    "nan": (None, "NaN in every field"),
    "garbage": (None, "outliers: each reading replaced by a draw 10x the sensor's range around zero"),
    "bias": ("bias", "a constant added (rad/s, m/s², Pa, m; gnss: m on every position axis)"),
    "noise": ("factor", "the sensor's white noise scaled by SIZE"),
    "delayed": ("delay_s", "each reading held back by SIZE seconds (stamped at its measurement instant)"),
    "intermittent": ("drop_probability", "each reading dropped with probability SIZE"),
}
_SENSOR_DEFAULTS = {
    "gyro": {"bias": 0.05, "noise": 10.0, "delayed": 0.05, "intermittent": 0.5},
    "accel": {"bias": 0.5, "noise": 10.0, "delayed": 0.05, "intermittent": 0.5},
    "baro": {"bias": 50.0, "noise": 10.0, "delayed": 0.1, "intermittent": 0.5},
    "gnss": {"bias": 5.0, "noise": 10.0, "delayed": 0.3, "intermittent": 0.5},
    "range": {"bias": 0.5, "noise": 10.0, "delayed": 0.1, "intermittent": 0.5},
}

#: target -> kind -> (size name or None, default size or None, meaning)
KINDS: dict[str, dict[str, tuple[str | None, float | None, str]]] = {
    **{s: {k: (n, _SENSOR_DEFAULTS[s].get(k), doc) for k, (n, doc) in _SENSOR_KINDS.items()} for s in SENSORS},
    "gimbal": {
        "stuck": (None, None, "frozen at its angle when the fault starts"),
        "rate": ("rate_rad_s", 2.0, "deflection slew rate limited to SIZE rad/s per axis"),
        "offset": ("offset_rad", 0.02, "SIZE rad added to both axes (a misaligned mount)"),
    },
    "wheel": {
        "dead": (None, None, "no torque"),
        "saturated": ("fraction", 0.1, "torque limited to SIZE of its maximum"),
    },
    "landing_motor": {
        "late": ("delay_s", 0.2, "ignition SIZE seconds after the fire command's instant (plus the nominal delay)"),
        "none": (None, None, "the motor does not ignite"),
        "weak": ("impulse_factor", 0.9, "thrust curve scaled by SIZE (impulse × SIZE)"),
        "early_burnout": ("burn_fraction", 0.8, "thrust ends after SIZE of the burn"),
    },
    **{
        n: {
            "kill": (None, None, "the node is killed (SIGKILL) at START"),
            "stall": (
                "stall_s",
                3.0,
                "the node stops replying for SIZE wall-clock seconds (graph only; not deterministic)",
            ),
            "nan": (None, None, "the node publishes NaN in every float field"),
        }
        for n in ("nav", "guidance", "control")
    },
}


#: the GNC nodes a fault can target: each acts on its own faults, at the sim time of the tick it answers
NODES = ("nav", "guidance", "control")


class FaultSpecError(ValueError):
    """A malformed fault specification (the message names the spec and what is wrong)."""


@dataclass(frozen=True)
class FaultSpec:
    """One parsed fault. ``axis`` is ``None`` (all axes) or 0/1/2 for a sensor's single axis; the start is either a
    sim time ``start_s`` or an event ``start_event`` plus ``offset_s``; ``duration_s`` is ``inf`` for the rest of
    the flight; ``size`` is the given or default magnitude (``None`` for kinds without one)."""

    text: str
    target: str
    kind: str
    size: float | None
    start_s: float | None
    start_event: str | None
    offset_s: float
    duration_s: float
    axis: int | None = None

    @property
    def sensor(self) -> str | None:
        """The sensor's name (``gyro`` of ``gyro.z``), or None for an actuator, the motor or a node."""
        base = self.target.split(".")[0]
        return base if base in SENSORS else None

    def start_time(self, events: dict[str, float]) -> float | None:
        """Sim time the fault starts given the event times seen so far (None: its event has not happened)."""
        if self.start_event is None:
            return self.start_s
        t = events.get(self.start_event)
        return None if t is None else t + self.offset_s

    def active(self, t_s: float, events: dict[str, float]) -> bool:
        """Whether the fault acts at sim time ``t_s`` (``start ≤ t < start + duration``)."""
        t0 = self.start_time(events)
        return t0 is not None and t0 <= t_s < t0 + self.duration_s


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_SPEC = re.compile(
    rf"^(?P<target>[a-z_]+(?:\.[xyz])?):(?P<kind>[a-z_]+)(?:=(?P<size>{_NUM}))?@(?P<start>[a-z_]+(?:[-+]{_NUM})?|{_NUM})"
    rf"(?:\+(?P<dur>{_NUM}))?$"
)


def _fail(text: str, why: str) -> FaultSpecError:
    return FaultSpecError(f"fault {text!r}: {why} (form TARGET:KIND[=SIZE]@START[+DURATION], see docs/faults.md)")


def parse_fault(text: str) -> FaultSpec:
    """Parse one ``TARGET:KIND[=SIZE]@START[+DURATION]`` (module docstring); raises :class:`FaultSpecError`."""
    s = str(text).strip()
    m = _SPEC.match(s)
    if m is None:
        raise _fail(s, "cannot parse it")
    target, kind = m["target"], m["kind"]
    base, _, ax = target.partition(".")
    if base not in KINDS:
        raise _fail(s, f"unknown target {target!r}; targets: {', '.join(KINDS)} (a sensor may take an axis: gyro.z)")
    if ax and base not in ("gyro", "accel"):
        raise _fail(s, f"only gyro and accel have axes, not {base!r}")
    if kind not in KINDS[base]:
        raise _fail(s, f"{base} has no fault {kind!r}; its kinds: {', '.join(KINDS[base])}")
    size_name, default, _doc = KINDS[base][kind]
    if m["size"] is not None and size_name is None:
        raise _fail(s, f"{base}:{kind} takes no size")
    size = float(m["size"]) if m["size"] is not None else default
    if size is not None and not math.isfinite(size):
        raise _fail(s, "the size must be finite")
    if kind in ("noise",) and size is not None and size < 0:
        raise _fail(s, "a noise factor must be >= 0")
    if kind == "intermittent" and not 0.0 <= size <= 1.0:
        raise _fail(s, "a drop probability must be in [0, 1]")
    if kind in ("delayed", "late", "stall") and size < 0:
        raise _fail(s, f"{size_name} must be >= 0")
    if kind == "weak" and not 0.0 < size <= 1.0:
        raise _fail(s, "an impulse factor must be in (0, 1]")
    if kind == "early_burnout" and not 0.0 < size < 1.0:
        raise _fail(s, "a burn fraction must be in (0, 1)")
    if kind == "saturated" and not 0.0 <= size <= 1.0:
        raise _fail(s, "a torque fraction must be in [0, 1]")
    start = m["start"]
    ev = re.match(rf"^(?P<ev>[a-z_]+)(?P<off>[-+]{_NUM})?$", start)
    if ev is not None:
        if ev["ev"] not in EVENTS:
            raise _fail(s, f"unknown event {ev['ev']!r}; events: {', '.join(EVENTS)}")
        start_s, start_event, offset = None, ev["ev"], float(ev["off"] or 0.0)
        if offset < 0.0:
            raise _fail(s, f"an offset from {ev['ev']} cannot be negative: the sim learns of an event when it happens")
    else:
        start_s, start_event, offset = float(start), None, 0.0
        if start_s < 0:
            raise _fail(s, "a start time must be >= 0")
    dur = math.inf if m["dur"] is None else float(m["dur"])
    if not dur > 0:
        raise _fail(s, "a duration must be > 0")
    if kind in ("kill", "stall") and base in NODES and m["dur"] is not None:
        why = "a killed node does not come back" if kind == "kill" else "a stall lasts its SIZE (wall-clock seconds)"
        raise _fail(s, f"{base}:{kind} takes no duration: {why}")
    axis = AXES.index(ax) if ax else None
    return FaultSpec(s, target, kind, size, start_s, start_event, offset, dur, axis)


def parse_faults(texts) -> list[FaultSpec]:
    """Parse a list of specs (the ``--fault`` options and the run config's ``faults:``); the first malformed one
    raises :class:`FaultSpecError`."""
    if isinstance(texts, str):
        texts = [texts]
    return [parse_fault(t) for t in (texts or [])]


def node_faults_param(specs: list[FaultSpec], node: str) -> str:
    """The ``faults`` parameter of GNC node ``node``: its specs, ';'-separated (what :class:`NodeFaults` reads)."""
    return ";".join(s.text for s in specs if s.target == node)


class NodeFaults:
    """The faults injected into one GNC node, acted on by the node itself at the sim time of each tick it answers
    (ROS-free: the nodes and the in-process runner share it).

    ``nan``: every float of the node's outputs is NaN while active. ``kill``: the node is gone from START (a node
    kills itself with SIGKILL at the first tick it answers at or after START — the sim time of a kill is then exact;
    in process the node's outputs stop). ``stall``: the node stops answering for ``SIZE`` wall-clock seconds at the
    first tick at or after START (a sleep in its callback; the graph only).

    A START at a flight event needs the event's time: :meth:`on_event` with each /vehicle/events entry. An event is
    published in the tick it happens in, as the samples a node answers; with an offset under one tick the first
    tick's outcome may depend on which arrived first (use an offset of a tick or more for an exact start).
    """

    def __init__(self, specs: list[FaultSpec] | str, node: str):
        if node not in NODES:
            raise ValueError(f"unknown node {node!r}; nodes: {', '.join(NODES)}")
        if isinstance(specs, str):
            specs = parse_faults([t for t in specs.split(";") if t.strip()])
        wrong = [s.text for s in specs if s.target != node]
        if wrong:
            raise FaultSpecError(f"faults {wrong} are not faults of the {node} node")
        self.node = node
        self.specs = list(specs)
        self.events: dict[str, float] = {}
        self._fired: set[int] = set()

    def __bool__(self) -> bool:
        return bool(self.specs)

    @property
    def needs_events(self) -> bool:
        """Whether a START is a flight event (the node must then listen to /vehicle/events)."""
        return any(s.start_event is not None for s in self.specs)

    def on_event(self, name: str, t_s: float) -> None:
        """A flight event happened (its first occurrence counts)."""
        self.events.setdefault(name, float(t_s))

    def nan(self, t_s: float) -> bool:
        """Whether the node's outputs of the tick at ``t_s`` are NaN."""
        return any(s.kind == "nan" and s.active(t_s + 1e-9, self.events) for s in self.specs)

    def killed(self, t_s: float) -> bool:
        """Whether the node is dead at the tick ``t_s`` (a ``kill`` has started)."""
        return any(s.kind == "kill" and s.active(t_s + 1e-9, self.events) for s in self.specs)

    def due(self, t_s: float) -> list[FaultSpec]:
        """The ``kill`` and ``stall`` faults whose START has come at the tick ``t_s``, each returned once."""
        out = []
        for i, s in enumerate(self.specs):
            if s.kind in ("kill", "stall") and i not in self._fired and s.active(t_s + 1e-9, self.events):
                self._fired.add(i)
                out.append(s)
        return out


def describe_kinds() -> str:
    """A plain-text table of every target, kind, size and default (``run_sil.py --fault help``)."""
    lines = []
    for target, kinds in KINDS.items():
        for kind, (size, default, doc) in kinds.items():
            sz = f"={size} (default {default:g})" if size is not None else ""
            lines.append(f"  {target}:{kind}{sz}  — {doc}")
    return "\n".join(lines)
