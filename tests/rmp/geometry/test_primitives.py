"""``Primitive.moved`` validates what it changes and gives what a fully validated copy would, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rmp
from rmp.errors import NonFiniteError, ShapeError

ROTATION = np.array([[0.0, -0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, 0.6]])
PRIMITIVES = {
    "sphere": rmp.Sphere([0.1, -0.2, 0.3], 0.15, velocity=[0.1, 0.0, 0.0]),
    "box": rmp.Box([0.1, -0.2, 0.3], [0.1, 0.2, 0.15], rotation=ROTATION),
    "capsule": rmp.Capsule([0.0, -0.3, 0.1], [0.2, 0.1, 0.5], 0.08),
    "plane": rmp.Plane([0.3, -0.4, 1.0], 0.2),
}


def _replaced(primitive, position, velocity):
    """What ``moved`` gives, by ``dataclasses.replace`` (every field validated again)."""
    velocity = primitive.velocity if velocity is None else velocity
    if isinstance(primitive, rmp.Capsule):
        shift = np.asarray(position, dtype=float) - primitive.position
        return dataclasses.replace(primitive, a=primitive.a + shift, b=primitive.b + shift, velocity=velocity)
    if isinstance(primitive, rmp.Plane):
        offset = float(np.dot(primitive.normal, np.asarray(position, dtype=float)))
        return dataclasses.replace(primitive, offset=offset, velocity=velocity)
    return dataclasses.replace(primitive, center=position, velocity=velocity)


def _fields(primitive) -> dict:
    return {f.name: getattr(primitive, f.name) for f in dataclasses.fields(primitive)}


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
@pytest.mark.parametrize("with_velocity", [False, True])
def test_moved_is_the_fully_validated_copy(kind, with_velocity):
    primitive = PRIMITIVES[kind]
    rng = np.random.default_rng(3)
    for _ in range(5):
        position = primitive.position + rng.uniform(-0.3, 0.3, 3)
        velocity = rng.normal(size=3) if with_velocity else None
        moved = primitive.moved(position.copy(), None if velocity is None else velocity.copy())
        expected = _replaced(primitive, position.copy(), None if velocity is None else velocity.copy())
        assert type(moved) is type(primitive)
        got, want = _fields(moved), _fields(expected)
        assert got.keys() == want.keys()
        for name, value in want.items():
            assert np.array_equal(got[name], value), (kind, name)
            assert np.asarray(got[name]).dtype == np.asarray(value).dtype
            if isinstance(value, np.ndarray):
                assert got[name].flags.writeable == value.flags.writeable, (kind, name)
        np.testing.assert_array_equal(moved.position, expected.position)
        assert moved is not primitive and np.array_equal(primitive.position, PRIMITIVES[kind].position)


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
def test_moved_rejects_what_a_new_primitive_rejects(kind):
    primitive = PRIMITIVES[kind]
    if kind != "plane":  # a plane takes its offset as given
        with pytest.raises(NonFiniteError):
            primitive.moved([np.nan, 0.0, 0.0])
    with pytest.raises(NonFiniteError):
        primitive.moved(primitive.position, [0.0, np.inf, 0.0])
    with pytest.raises((ShapeError, ValueError)):
        primitive.moved([0.0, 0.0])
    with pytest.raises(ShapeError):
        primitive.moved(primitive.position, [0.0, 0.0, 0.0, 0.0])


def test_a_subclass_is_moved_through_its_own_validation():
    seen = []

    @dataclasses.dataclass(frozen=True, eq=False)
    class Ball(rmp.Sphere):
        def __post_init__(self):
            super().__post_init__()
            seen.append(self.center.copy())

    ball = Ball([0.0, 0.0, 0.5], 0.1)
    moved = ball.moved([0.1, 0.0, 0.5])
    assert type(moved) is Ball and len(seen) == 2
    np.testing.assert_array_equal(seen[-1], [0.1, 0.0, 0.5])


def test_a_replaced_obstacle_packs_like_a_new_set():
    """``ObstacleSet.replace`` leaves the arrays and ``moving`` flag of a set made with the new list."""
    from rmp.geometry.obstacle_set import ObstacleSet

    still = [rmp.Sphere([0.4, 0.0, 0.5], 0.1), PRIMITIVES["box"], PRIMITIVES["capsule"], PRIMITIVES["plane"]]
    packed = ObstacleSet(still)
    assert not packed.moving
    steps = [(0, [0.0, 0.2, 0.0]), (2, [-0.0, 0.0, 0.1]), (0, [0.0, -0.0, 0.0]), (1, None), (2, [0.0] * 3)]
    for (index, velocity), moving in zip(steps, [True, True, True, True, False], strict=True):
        still[index] = still[index].moved(still[index].position + 0.05, velocity)
        assert packed.replace(index, still[index])
        fresh = ObstacleSet(still)
        assert packed.moving == fresh.moving
        for name in ("kinds", "params", "velocities"):
            assert np.array_equal(getattr(packed, name), getattr(fresh, name)), name
        assert packed.moving == moving  # velocity None above: the obstacle kept its own
    assert not packed.replace(0, PRIMITIVES["box"]) and not packed.replace(9, still[0])
