"""A goal's orientation error: the angle of the clipped cosine, the same bits as ``np.clip``'s."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from scenarios.build import Goal


def _reference(goal: Goal, rotation: np.ndarray) -> float:
    if goal.rotation is not None:
        cos = 0.5 * (np.trace(goal.rotation.T @ rotation) - 1.0)
    else:
        cos = np.dot(rotation[:, "xyz".index(goal.frame_axis)], goal.axis)
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_orientation_error_is_the_clipped_arccos_bit_for_bit():
    rng = np.random.default_rng(2)
    asked = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    goals = [
        Goal(np.zeros(3), rotation=asked),
        Goal(np.zeros(3), axis=np.array([0.0, 0.0, -1.0]), frame_axis="z"),
        Goal(np.zeros(3), axis=np.array([0.6, 0.0, 0.8]), frame_axis="x"),
    ]
    rotations = [asked, -np.eye(3), np.eye(3), np.diag([1.0, -1.0, -1.0])]  # angles 0 and pi: |cos| near 1
    rotations += [pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(200)]
    rotations += [1.0000001 * np.eye(3), np.full((3, 3), np.nan)]  # a cosine past 1, a NaN
    for goal in goals:
        for rotation in rotations:
            got, want = goal.orientation_error(rotation), _reference(goal, rotation)
            assert isinstance(got, float)
            assert np.array_equal(got, want, equal_nan=True) and np.signbit(got) == np.signbit(want)
    assert Goal(np.zeros(3)).orientation_error(asked) == 0.0
