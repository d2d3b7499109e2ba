"""The controller's look-up of its past reference picks the row a search of every row picks, any clock."""

from __future__ import annotations

import math

import numpy as np
import pytest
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


class _Numpy:
    """The tick's arithmetic in numpy (the controller's formulas), to check the compiled tick bit for bit."""

    def __init__(self, controller):
        self.q, self.v, self.a = controller._q.copy(), controller._v.copy(), np.zeros(controller._v.shape)
        self.past_q, self.past_v = controller._past_q.copy(), controller._past_v.copy()

    def tick(self, controller, q_m, v_m, h, row, count, a_next, fresh):
        self.v += h * self.a
        self.q += h * self.v
        slot = (count - 1) % len(self.past_q)
        self.past_q[slot], self.past_v[slot] = self.q, self.v
        q_then, v_then = (self.q, self.v) if row is None else (self.past_q[row], self.past_v[row])
        beta = 1.0 - math.exp(-h / controller.blend_s) if h > 0.0 and fresh else 0.0
        dq, dv = beta * (q_m - q_then), beta * (v_m - v_then)
        self.q += dq
        self.v += dv
        self.past_q[: min(count, len(self.past_q))] += dq
        self.past_v[: min(count, len(self.past_v))] += dv
        self.a = np.array(a_next, dtype=float)
        v_next = self.v + controller.dt * self.a
        q_next = self.q + controller.dt * v_next
        q_next = np.minimum(np.maximum(q_next, controller._q_min), controller._q_max)
        return q_next, np.minimum(np.maximum(v_next, controller._v_low), controller._v_max)


class _Noisy:
    def __init__(self, robot):
        self.robot, self.rng = robot, np.random.default_rng(4)

    def step(self, q, v):
        return self.rng.normal(0.0, 3.0, self.robot.nv)


@pytest.mark.parametrize("lag", [0, 3])
def test_the_compiled_tick_is_the_numpy_tick(panda, lag):
    """Integration, ring, blend (with a late, noisy sample) and command equal the numpy formulas exactly."""
    flow = _Noisy(panda)
    controller = rmp.Controller(flow, DT)
    controller.reset(panda.home)
    controller.update(panda.home, np.zeros(panda.nv), 0.0, now=0.0)
    mirror, rng = _Numpy(controller), np.random.default_rng(5)
    mirror.a = controller._a.copy()
    for k in range(1, 120):
        now, sample_t = k * DT, max(k - lag, 0) * DT
        q_m = panda.home + rng.normal(0.0, 1e-3, panda.nq)
        v_m = rng.normal(0.0, 1e-2, panda.nv)
        flow.rng, replay = np.random.default_rng(k), np.random.default_rng(k)
        before = controller._count
        command = controller.update(q_m, v_m, sample_t, now=now)
        row = controller._past(sample_t)
        q_target, v_target = mirror.tick(
            controller,
            q_m,
            v_m,
            now - (k - 1) * DT,
            row,
            before + 1,
            replay.normal(0.0, 3.0, panda.nv),
            k > lag,
        )
        np.testing.assert_array_equal(controller._q, mirror.q)
        np.testing.assert_array_equal(controller._v, mirror.v)
        np.testing.assert_array_equal(command.q, q_target)
        np.testing.assert_array_equal(command.v, v_target)
        np.testing.assert_array_equal(command.qdd, mirror.a)
