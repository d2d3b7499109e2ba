"""The control loop a driver calls: integration, blending, braking on bad or stale states, late ticks."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.errors import InvalidGain

DT = 0.001
TARGET = {"panda": [0.5, 0.2, 0.4], "ur5": [0.35, 0.4, 0.3], "xarm7": [0.45, 0.25, 0.3]}


@pytest.fixture(scope="module", params=["panda", "ur5"])
def arm(request):
    from tests.conftest import load_robot

    return load_robot(request.param)


def reach_flow(robot):
    return rmp.Flow(
        robot,
        leaves=[
            rmp.leaves.Target(robot.ee_frame, TARGET[robot.name]),
            rmp.leaves.JointLimits(),
            rmp.leaves.JointVelocityCap(),
            rmp.leaves.Damping(),
        ],
    )


def moving(robot, ticks=300, blend_s=0.05):
    """A controller that has driven an ideal arm (which follows its targets) for ``ticks``; its last state."""
    controller = rmp.Controller(reach_flow(robot), DT, blend_s=blend_s)
    controller.reset(robot.home)
    q, v = robot.home.copy(), np.zeros(robot.nv)
    for k in range(ticks):
        cmd = controller.update(q, v, k * DT)
        assert cmd.status == "ok"
        q, v = cmd.q, cmd.v
    assert np.abs(v).max() > 0.05  # it is moving
    return controller, q, v, (ticks - 1) * DT


def brake_out(controller, robot, sample, t0, ticks=2000):
    """Feed ``sample(k) -> (q, v, t)`` for ``ticks``; return the commands."""
    commands = []
    for k in range(ticks):
        commands.append(controller.update(*sample(k), now=t0 + (k + 1) * DT))
    return commands


def assert_braked(commands, robot, status, previous_v):
    """Every command has ``status``, decelerates within a_max, stays in the limits, and ends at rest."""
    assert all(c.status == status for c in commands), {c.status for c in commands}
    v_prev = previous_v
    for c in commands:
        assert np.all(np.abs(c.qdd) <= robot.a_max * (1 + 1e-9))
        assert np.all(np.abs(c.v - v_prev) <= robot.a_max * DT * (1 + 1e-9) + 1e-12)
        assert np.all(c.q >= robot.q_min) and np.all(c.q <= robot.q_max)
        v_prev = c.v
    assert np.all(commands[-1].v == 0.0)
    # the direction of motion is kept while braking (a path-preserving stop)
    first = commands[0].v
    assert np.allclose(first / np.linalg.norm(first), previous_v / np.linalg.norm(previous_v), atol=1e-9)


def test_nan_state_brakes_to_rest(arm):
    controller, q, v, t = moving(arm)
    commands = brake_out(controller, arm, lambda k: (q * np.nan, v, t + (k + 1) * DT), t)
    assert_braked(commands, arm, "invalid", v)


def test_wrong_shape_brakes_to_rest(arm):
    controller, q, v, t = moving(arm)
    commands = brake_out(controller, arm, lambda k: (q[:-1], v, t + (k + 1) * DT), t)
    assert_braked(commands, arm, "invalid", v)
    # nor does a non-array, or a non-finite time, raise
    assert controller.update("no", None, t).status == "invalid"
    assert controller.update(q, v, float("nan")).status == "invalid"


def test_stale_state_brakes_after_max_age(arm):
    controller, q, v, t = moving(arm)
    ticks = int(round(controller.max_age_s / DT))
    # the sample does not advance: still fresh enough for max_age_s, then stale
    early = [controller.update(q, v, t, now=t + (k + 1) * DT) for k in range(ticks - 1)]
    assert all(c.status == "ok" for c in early)
    last_v = early[-1].v
    commands = brake_out(controller, arm, lambda k: (q, v, t), t + ticks * DT)  # ages > max_age_s
    assert commands[0].status == "stale"
    assert np.all(np.abs(commands[0].v - last_v) <= arm.a_max * 2 * DT * (1 + 1e-9))  # one tick late
    assert_braked(commands[1:], arm, "stale", commands[0].v)


def test_stale_without_a_clock_counts_ticks(arm):
    """Without ``now``, every call is one period: a sample that stops advancing goes stale after max_age_s."""
    controller, q, v, t = moving(arm)
    statuses = [controller.update(q, v, t).status for _ in range(200)]
    first_stale = statuses.index("stale")
    assert statuses[:first_stale] == ["ok"] * first_stale
    assert first_stale == pytest.approx(controller.max_age_s / DT, abs=1)
    assert set(statuses[first_stale:]) == {"stale"}


def test_brake_stays_inside_joint_limits(arm):
    """Heading fast into a limit, the brake lands on it rather than leaving the limits."""
    controller = rmp.Controller(reach_flow(arm), DT)
    q = arm.home.copy()
    q[0] = arm.q_max[0] - 0.01
    controller.reset(q)
    controller.update(q, np.zeros(arm.nv), 0.0)
    controller._v[:] = 0.0  # noqa: SLF001 - put the reference in motion towards the limit
    controller._v[0] = arm.v_max[0]  # noqa: SLF001
    commands = [controller.update(q * np.nan, q, 0.0) for _ in range(500)]
    assert all(c.status == "invalid" for c in commands)
    assert all(np.all(c.q <= arm.q_max) and np.all(c.q >= arm.q_min) for c in commands)
    assert commands[-1].v[0] == 0.0 and commands[-1].q[0] == pytest.approx(arm.q_max[0])


def test_braking_then_resumes_when_samples_are_back(arm):
    controller, q, v, t = moving(arm)
    for k in range(5):
        controller.update(q * np.nan, v, t + (k + 1) * DT)
    ref_q, ref_v = controller.reference
    statuses = []
    for k in range(2000):
        cmd = controller.update(ref_q, ref_v, t + (k + 6) * DT)
        ref_q, ref_v = cmd.q, cmd.v
        statuses.append(cmd.status)
    assert statuses[0] == "braking"
    first_ok = statuses.index("ok")
    assert set(statuses[:first_ok]) == {"braking"} and set(statuses[first_ok:]) == {"ok"}


def test_jump_in_time_is_capped(arm):
    controller, q, v, t = moving(arm)
    q_ref, v_ref = controller.reference
    cmd = controller.update(q, v, t + 10.0)  # ten seconds late
    assert cmd.status == "ok"
    h = controller.max_step_s
    assert h == pytest.approx(4 * DT)
    # the reference advanced over h (not 10 s): the targets moved about (h + dt) v, not 10 v
    step = np.abs(cmd.q - q_ref)
    assert np.all(step <= (h + DT) * (np.abs(v_ref) + (h + DT) * 200.0) + 1e-9)
    assert np.linalg.norm(cmd.q - q) < 0.05
    # a late tick within the cap integrates over the real elapsed time
    controller2, q2, v2, t2 = moving(arm, blend_s=1e9)  # no blending: the integration alone
    before, v_before = controller2.reference
    a = controller2.last.qdd
    controller2.update(q2, v2, t2 + 3 * DT)
    after, v_after = controller2.reference
    np.testing.assert_allclose(v_after, v_before + 3 * DT * a, atol=1e-12)
    np.testing.assert_allclose(after, before + 3 * DT * v_after, atol=1e-12)


def test_blending_has_no_drift_and_no_jump(arm):
    """A robot that lags its targets by a constant offset: the reference follows it, without jumping."""
    controller = rmp.Controller(rmp.Flow(arm, leaves=[rmp.leaves.Damping()]), DT, blend_s=0.05)
    q0 = arm.home.copy()
    controller.reset(q0)
    offset = np.full(arm.nv, 0.02)
    gaps = []
    for k in range(1000):
        cmd = controller.update(q0 + offset, np.zeros(arm.nv), k * DT)
        gaps.append(np.abs(cmd.q - (q0 + offset)).max())
        assert np.abs(cmd.q - q0).max() <= 0.02 + 1e-9  # never overshoots the measurement
    steps = np.abs(np.diff(gaps))
    assert steps.max() < 0.02 * 0.05  # no jump: a few percent of the gap per tick
    assert gaps[-1] < 1e-3 * gaps[0] + 1e-6  # no drift: the gap decays (1 s = 20 time constants)


def test_exact_realization_is_the_flows_closed_loop(arm):
    """With an arm that realizes every command exactly, the controller is ``flow.step`` on the true state."""
    flow = reach_flow(arm)
    controller = rmp.Controller(reach_flow(arm), DT)
    controller.reset(arm.home)
    q, v = arm.home.copy(), np.zeros(arm.nv)
    for k in range(500):
        qdd = flow.step(q, v)
        cmd = controller.update(q, v, k * DT)
        np.testing.assert_allclose(cmd.qdd, qdd, atol=1e-6 * (1 + np.abs(qdd).max()))
        v = v + DT * qdd
        q = q + DT * v
        np.testing.assert_allclose(cmd.v, v, atol=1e-9)


def test_bad_parameters_raise_typed_errors(panda):
    flow = reach_flow(panda)
    for kwargs in (
        {"dt": 0.0},
        {"dt": float("nan")},
        {"dt": DT, "max_age_s": -1.0},
        {"dt": DT, "blend_s": -1},
    ):
        dt = kwargs.pop("dt")
        with pytest.raises(InvalidGain, match="Controller"):
            rmp.Controller(flow, dt, **kwargs)
    with pytest.raises(InvalidGain, match="max_step_s"):
        rmp.Controller(flow, DT, max_step_s=DT / 2)
