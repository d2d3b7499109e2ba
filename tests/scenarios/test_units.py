"""Pieces of the scenario machinery with closed-form answers: motions, distances, tracking, writes."""

import json
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rmp.geometry import Box, Capsule, Plane, Sphere
from scenarios.metrics import contact_episodes, limit_violations
from scenarios.obstacles import ObstacleMotion, point_distance
from scenarios.output import write_bytes, write_json, write_npz
from scenarios.progress import GoalTracker
from scenarios.reach import reach_estimate
from scenarios.schema import SphereSpec
from tests.conftest import ALL_ROBOTS


def _sphere(motion):
    return SphereSpec.model_validate({"type": "sphere", "center": [0, 0, 1], "radius": 0.1, "motion": motion})


def test_constant_velocity_motion():
    motion = ObstacleMotion.of(_sphere({"velocity": [0.1, -0.2, 0.0]}))
    np.testing.assert_allclose(motion.position(2.0), [0.2, -0.4, 1.0])
    np.testing.assert_allclose(motion.velocity(5.0), [0.1, -0.2, 0.0])


def test_waypoint_motion_stops_at_the_end():
    motion = ObstacleMotion.of(_sphere({"waypoints": [[1, 0, 1], [1, 1, 1]], "speed_mps": 0.5}))
    np.testing.assert_allclose(motion.position(1.0), [0.5, 0, 1])
    np.testing.assert_allclose(motion.velocity(1.0), [0.5, 0, 0])
    np.testing.assert_allclose(motion.position(3.0), [1, 0.5, 1])
    np.testing.assert_allclose(motion.position(10.0), [1, 1, 1])
    np.testing.assert_allclose(motion.velocity(10.0), 0)


def test_waypoint_motion_loops_back_and_forth():
    motion = ObstacleMotion.of(_sphere({"waypoints": [[1, 0, 1]], "speed_mps": 1.0, "loop": True}))
    np.testing.assert_allclose(motion.position(0.25), [0.25, 0, 1])
    np.testing.assert_allclose(motion.position(1.5), [0.5, 0, 1])
    np.testing.assert_allclose(motion.velocity(1.5), [-1, 0, 0])
    np.testing.assert_allclose(motion.position(2.25), [0.25, 0, 1])


def _walked(points, speed, loop, t):
    """The polyline's point and velocity at ``t``, piece by piece (the reference of ``ObstacleMotion``)."""
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = float(lengths.sum())
    s, sign = speed * max(t, 0.0), 1.0
    if loop:
        s = s % (2.0 * total)
        if s > total:
            s, sign = 2.0 * total - s, -1.0
    elif s >= total:
        return points[-1], np.zeros(3)
    for segment, length, origin in zip(np.diff(points, axis=0), lengths, points[:-1], strict=True):
        if s <= length and length > 0:
            return origin + segment / length * s, sign * speed * (segment / length)
        s -= length
    return points[-1], np.zeros(3)


@settings(max_examples=80, deadline=None)
@given(st.floats(0, 20), st.floats(0.05, 2.0), st.booleans())
def test_waypoint_state_is_the_walk_along_the_pieces_bit_for_bit(t, speed, loop):
    waypoints = [[0.3, 0.2, 1.0], [0.3, 0.2, 1.0], [0.5, -0.1, 0.7], [0.1, 0.0, 0.4]]  # one piece of length 0
    motion = ObstacleMotion.of(_sphere({"waypoints": waypoints, "speed_mps": speed, "loop": loop}))
    position, velocity = motion.state(t)
    want_position, want_velocity = _walked(motion.points, speed, loop, t)
    np.testing.assert_array_equal(position, want_position)
    np.testing.assert_array_equal(velocity, want_velocity)


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 20), st.floats(0.05, 2.0), st.booleans())
def test_state_is_position_and_velocity_in_one(t, speed, loop):
    for motion in (
        ObstacleMotion.of(_sphere({"waypoints": [[1, 0, 1], [1, 1, 0]], "speed_mps": speed, "loop": loop})),
        ObstacleMotion.of(_sphere({"velocity": [speed, -0.2, 0.0]})),
    ):
        position, velocity = motion.state(t)
        np.testing.assert_array_equal(position, motion.position(t))
        np.testing.assert_array_equal(velocity, motion.velocity(t))


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 20), st.floats(0.05, 2.0))
def test_waypoint_speed_is_bounded(t, speed):
    motion = ObstacleMotion.of(
        _sphere({"waypoints": [[1, 0, 1], [1, 1, 0]], "speed_mps": speed, "loop": True})
    )
    step = 1e-3
    moved = np.linalg.norm(motion.position(t + step) - motion.position(t))
    assert moved <= speed * step * (1 + 1e-6)


def test_point_distances():
    p = np.array([0.0, 0.0, 1.0])
    assert point_distance(Sphere([0, 0, 0], 0.5), p) == pytest.approx(0.5)
    assert point_distance(Box([0, 0, 0], [0.2, 0.2, 0.2]), p) == pytest.approx(0.8)
    assert point_distance(Box([0, 0, 1], [0.2, 0.3, 0.4]), p) == pytest.approx(-0.2)
    assert point_distance(Capsule([-1, 0, 0], [1, 0, 0], 0.1), p) == pytest.approx(0.9)
    assert point_distance(Plane([0, 0, 1], 0.25), p) == pytest.approx(0.75)


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_reach_estimate_bounds_reachable_points(name):
    import pinocchio as pin

    import robots

    robot = robots.load(name)
    shoulder, reach = reach_estimate(name)
    rng = np.random.default_rng(0)
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.ee_frame)
    for _ in range(200):
        q = rng.uniform(robot.q_min, robot.q_max)
        pin.framesForwardKinematics(robot.model, data, q)
        assert np.linalg.norm(data.oMf[frame].translation - shoulder) <= reach + 1e-9


def test_goal_tracker_hold_and_order():
    tracker = GoalTracker([0.0, 0.5])
    assert tracker.update(0.1, True)  # first target, no hold: done at once
    assert not tracker.update(0.2, True)  # second: hold starts
    assert not tracker.update(0.4, False)  # left the tolerance: hold restarts
    assert not tracker.update(0.5, True)
    assert not tracker.update(0.9, True)
    assert tracker.update(1.0, True) and tracker.done
    assert tracker.first_reached_s == [0.1, 0.2]
    assert tracker.time_to_target_s == 0.2


def test_goal_tracker_never_reached():
    tracker = GoalTracker([0.0])
    for t in np.arange(0, 1, 0.1):
        tracker.update(t, False)
    assert not tracker.done and tracker.time_to_target_s is None


def test_atomic_writes(tmp_path):
    write_json(
        tmp_path / "a.json", {"x": np.float64(1.5), "y": float("inf"), "z": np.arange(3), "b": np.bool_(1)}
    )
    assert json.loads((tmp_path / "a.json").read_text()) == {"x": 1.5, "y": None, "z": [0, 1, 2], "b": True}
    write_npz(tmp_path / "s.npz", {"t": np.arange(4.0)})
    np.testing.assert_array_equal(np.load(tmp_path / "s.npz")["t"], np.arange(4.0))
    assert sorted(os.listdir(tmp_path)) == ["a.json", "s.npz"]


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "f.bin"
    write_bytes(path, b"old")

    def broken_fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(KeyboardInterrupt):
        write_bytes(path, b"new")
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["f.bin"]


def test_contact_episodes_and_limit_violations():
    assert contact_episodes(np.array([0, 1, 1, 0, 1, 0, 0, 1], dtype=bool)) == 3
    assert contact_episodes(np.zeros(0, dtype=bool)) == 0
    q = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, -2.0], [0.5, 0.5]])
    assert limit_violations(q, np.array([-1.0, -1.0]), np.array([1.0, 1.0])) == 2
