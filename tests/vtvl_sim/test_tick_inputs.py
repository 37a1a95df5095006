"""The sim's lockstep policy: safe command on timeout and on a non-finite command; the fire latch."""

from __future__ import annotations

import numpy as np

from vtvl_common.lockstep import Barrier
from vtvl_sim.tick_inputs import CMD, MOTOR, resolve_inputs


def test_timeout_gives_safe_command_one_fault_and_latches_nothing_new():
    b = Barrier([CMD, MOTOR])
    b.offer(MOTOR, 20, True)
    cmd, fire, events, ok, _off = resolve_inputs(b, 20, True, 2.0, False, False)
    assert ok and cmd.tolist() == [0.0, 0.0, 0.0]
    assert fire  # the motor input did arrive
    assert [(e.name, e.values["topic"], e.level) for e in events] == [("fault", CMD, 1)]
    b.offer(MOTOR, 40, False)
    cmd, fire, events, ok, _off = resolve_inputs(b, 40, True, 2.0, False, fire)
    assert fire and events == []  # /control/cmd already lost: no fault every tick; a solid motor stays lit


def test_abort_on_timeout_and_recovery():
    b = Barrier([CMD])
    *_, ok = resolve_inputs(b, 20, True, 2.0, True, False)
    assert not ok
    b.offer(CMD, 40, np.array([0.1, 0.0, 0.0]))
    cmd, _, events, ok, _off = resolve_inputs(b, 40, False, 2.0, True, False)
    assert ok and cmd[0] == 0.1 and [e.name for e in events] == ["fault_cleared"]


def test_non_finite_command_is_refused():
    b = Barrier([CMD])
    b.offer(CMD, 20, np.array([np.nan, 0.0, np.inf]))
    cmd, _, events, ok, _off = resolve_inputs(b, 20, False, 2.0, False, False)
    assert ok and cmd.tolist() == [0.0, 0.0, 0.0] and events[0].values["kind"] == "bad_command"
