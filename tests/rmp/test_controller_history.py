"""The controller's look-up of its past reference picks the row a search of every row picks, any clock."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp

DT = 0.001


class _Still:
    """A flow that asks for no acceleration (the look-up, not the flow, is under test)."""

    def __init__(self, robot):
        self.robot = robot

    def step(self, q, v):
        return np.zeros(self.robot.nv)


def _reference_row(controller, t):
    """The row of the latest stored time not after ``t``: every stored row searched, lowest index on ties."""
    stored = min(controller._count, len(controller._past_t))
    times = controller._past_t[:stored]
    eligible = np.flatnonzero(times <= t + 1e-9 * controller.dt)
    return int(eligible[np.argmax(times[eligible])]) if eligible.size else None


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.sampled_from([1.0, 1.0, 1.0, 0.0, 2.5, -3.0, 7.0]), min_size=1, max_size=140),
    lag=st.integers(0, 60),
)
def test_past_row_is_the_searched_row(panda, steps, lag):
    """Steps of one period, repeated times, jumps, a clock that goes back; samples ``lag`` ticks old."""
    controller = rmp.Controller(_Still(panda), DT)
    controller.reset(panda.home)
    now, rows = 0.0, 0
    q, v = panda.home.copy(), np.zeros(panda.nv)
    for k, step in enumerate(steps):
        now += step * DT
        sample_t = now - lag * DT
        controller.update(q, v, sample_t, now=now)
        for t in (sample_t, now, now - 0.5 * DT, now - 100 * DT):
            assert controller._past(t) == _reference_row(controller, t), (k, t)
            rows += 1
    assert rows > 0


def test_commands_stay_inside_the_limits(panda):
    """The hand-out of targets clips like ``np.clip``: inside the position and velocity limits, exactly."""
    controller = rmp.Controller(_Still(panda), DT)
    controller.reset(panda.home)
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rng.normal(0.0, 1e5, panda.nv)
        command = controller._command(a, 0.0, "ok")
        v_next = controller._v + DT * controller._a
        q_next = controller._q + DT * v_next
        np.testing.assert_array_equal(command.q, np.clip(q_next, panda.q_min, panda.q_max))
        np.testing.assert_array_equal(command.v, np.clip(v_next, -panda.v_max, panda.v_max))
