"""Compiled primitive distances against coal; their gradients and curvatures against finite differences."""

from __future__ import annotations

import coal
import numpy as np
import pytest

import rmp
from rmp.geometry.obstacle_set import ObstacleSet

ROTATION = np.array([[0.0, -0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, 0.6]])
PRIMITIVES = {
    "sphere": rmp.Sphere([0.1, -0.2, 0.3], 0.15),
    "box": rmp.Box([0.1, -0.2, 0.3], [0.1, 0.2, 0.15], rotation=ROTATION),
    "capsule": rmp.Capsule([0.0, -0.3, 0.1], [0.2, 0.1, 0.5], 0.08),
    "plane": rmp.Plane([0.3, -0.4, 1.0], 0.2),
}


def coal_distance(primitive, point: np.ndarray) -> float:
    """Distance from ``point`` (outside) to ``primitive`` by coal's GJK (plane: its closed form)."""
    if isinstance(primitive, rmp.Plane):
        return float(primitive.normal @ point - primitive.offset)
    if isinstance(primitive, rmp.Sphere):
        shape, tf = coal.Sphere(primitive.radius), coal.Transform3s(np.eye(3), primitive.center)
    elif isinstance(primitive, rmp.Box):
        shape = coal.Box(*(2.0 * primitive.half_extents))
        tf = coal.Transform3s(primitive.rotation, primitive.center)
    else:
        axis = primitive.b - primitive.a
        length = np.linalg.norm(axis)
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        shape = coal.Capsule(primitive.radius, length)
        tf = coal.Transform3s(np.column_stack([x, np.cross(z, x), z]), 0.5 * (primitive.a + primitive.b))
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.gjk_tolerance = 1e-10
    return coal.distance(shape, tf, coal.Sphere(1e-12), coal.Transform3s(np.eye(3), point), request, result)


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
def test_signed_distance_matches_coal_outside(kind):
    primitive = PRIMITIVES[kind]
    points = np.random.default_rng(0).uniform(-0.8, 0.8, (200, 3))
    phi = ObstacleSet([primitive]).distances(points)[:, 0]
    outside = phi > 1e-3
    assert outside.sum() > 50
    expected = [coal_distance(primitive, p) for p in points[outside]]
    np.testing.assert_allclose(phi[outside], expected, atol=1e-7)


def test_inside_distances_are_negative_depths():
    """Sphere: ``|w| - R``; box: the largest ``|l_i| - h_i``; a point at the centre is deepest."""
    box, sphere = PRIMITIVES["box"], PRIMITIVES["sphere"]
    points = np.array([sphere.center, box.center + ROTATION @ [0.05, 0, 0]])
    phi = ObstacleSet([sphere, box]).distances(points)
    assert phi[0, 0] == pytest.approx(-0.15)
    assert phi[1, 1] == pytest.approx(max(0.05 - 0.1, -0.2, -0.15))


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
@pytest.mark.parametrize("seed", range(3))
def test_gradient_and_curvature_match_finite_differences(kind, seed):
    """``n = grad phi`` and ``r^T H r = d^2/dt^2 phi(p + t r)`` at random points, inside and outside."""
    rng = np.random.default_rng(seed)
    obstacles = ObstacleSet([PRIMITIVES[kind]])
    points = rng.uniform(-0.6, 0.8, (40, 3))
    r = rng.normal(size=(40, 3))
    n, quad, phi = obstacles.terms(points, np.zeros(40, dtype=int), r)
    np.testing.assert_allclose(phi, obstacles.distances(points)[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    h = 1e-5
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        fd = (obstacles.distances(points + step)[:, 0] - obstacles.distances(points - step)[:, 0]) / (2 * h)
        np.testing.assert_allclose(n[:, k], fd, atol=1e-6)
    second = (
        obstacles.distances(points + h * r)[:, 0] - 2 * phi + obstacles.distances(points - h * r)[:, 0]
    ) / h**2
    np.testing.assert_allclose(quad, second, atol=2e-3, rtol=1e-3)
