"""In-process runner: the same core objects as the graph, called in the same tick order, without DDS.

For Monte Carlo campaigns and for tests. The sim node's loop is: publish tick k (outputs of the last
step), collect the tick-k inputs, step. Here the "inputs" come from calling the controller core directly.
Given a seed, the truth trajectory is identical to the graph's (tests/graph/test_lockstep.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vtvl_common.vehicle.config import VehicleConfig
from vtvl_sim.plant import Plant
from vtvl_sim.summary import FlightSummary

__all__ = ["InProcessResult", "iter_outputs", "run_in_process"]


@dataclass
class InProcessResult:
    """Summary plus the truth at every tick (arrays indexed by tick)."""

    summary: dict[str, Any]
    t_s: np.ndarray
    p_n: np.ndarray
    v_n: np.ndarray
    q_nb: np.ndarray
    omega_b: np.ndarray
    outputs: list[Any] = field(default_factory=list)


def iter_outputs(plant: Plant, commander: Any | None, vehicle: VehicleConfig) -> Iterator[Any]:
    """The plant's tick outputs, commanded in the sim node's order: output k, then the tick-k command
    (``commander.step(t_k)``, stamps built as the sim builds them), then the step to k+1."""
    tick_ns = round(vehicle.integration.tick_s * 1e9)  # stamps exactly as the graph's sim node makes them
    out = plant.initial_output()
    k, fire = 0, False
    while True:
        yield out
        if out.done:
            return
        if commander is None:
            cmd = np.zeros(3)
        else:
            cmd, f = commander.step((k * tick_ns) * 1e-9)
            fire = fire or bool(f)
        out = plant.step(np.asarray(cmd, dtype=float), fire)
        k += 1


def run_in_process(
    vehicle: VehicleConfig,
    seed: int,
    commander: Any | None = None,
    config_dir: Path | None = None,
    keep_outputs: bool = False,
    on_tick: Callable[[Any], None] | None = None,
) -> InProcessResult:
    """Fly one flight in this process.

    Parameters
    ----------
    vehicle : VehicleConfig
        Validated vehicle (motor paths absolute, or relative to ``config_dir``).
    seed : int
        Run seed.
    commander : object with ``step(t_s) -> (moment_b_nm (3,), fire_landing bool)``, optional
        The controller core; ``None`` = zero command, no landing fire (the graph's ``--controller none``).
    keep_outputs : bool
        Keep every TickOutput (memory!) in the result.
    on_tick : callable, optional
        Called with each tick's output (progress, custom logging).
    """
    plant = Plant.from_config(vehicle, Path(config_dir or Path.cwd()), seed)
    summary = FlightSummary(vehicle)
    ts, ps, vs, qs, ws, outs = [], [], [], [], [], []
    wall0 = time.perf_counter()
    for out in iter_outputs(plant, commander, vehicle):
        tr = out.truth
        ts.append(tr.t_s)
        ps.append(tr.p_n)
        vs.append(tr.v_n)
        qs.append(tr.q_nb)
        ws.append(tr.omega_b)
        if keep_outputs:
            outs.append(out)
        summary.update(out)
        if on_tick is not None:
            on_tick(out)
    res = summary.finish(wall_time_s=time.perf_counter() - wall0)
    return InProcessResult(res, np.array(ts), np.array(ps), np.array(vs), np.array(qs), np.array(ws), outs)
