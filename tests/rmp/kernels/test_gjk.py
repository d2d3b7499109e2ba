"""The compiled GJK distance of polytopes, against coal on random hulls, boxes, overlaps and far pairs."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rmp.kernels.gjk import (
    CONTACT,
    FAR,
    INSIDE,
    SEPARATED,
    cube_cell,
    cube_directions,
    gjk_distance,
)
from rmp.maps.convex_hulls import SCAN_VERTICES, _usable, pack, polytope

TOL = 1e-10


def _packed(*shapes):
    """Pack ``shapes`` as objects of a geometry model on the universe joint (identity placements)."""
    model = pin.GeometryModel()
    for i, shape in enumerate(shapes):
        model.addGeometryObject(pin.GeometryObject(f"g{i}", 0, pin.SE3.Identity(), shape))
    return pack(model)


def _placement(rng, offset):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(rng.normal(size=4)).as_matrix()
    T[:3, 3] = offset
    return T


def _gjk(h, Ta, Tb, far=np.inf, climb=True):
    hulls = h.hulls.copy()
    if not climb:
        hulls[:, 2] = 0
    out = np.zeros((3, 3))
    d0 = Tb[:3, 3] - Ta[:3, 3]
    status, d, iterations = gjk_distance(
        h.vertices, h.neighbours, h.offsets, hulls, h.table, 0, Ta, 1, Tb, d0, 1e-6, far, TOL, out,
        np.zeros((4, 10)), np.zeros((2, 4), dtype=np.int64),
    )  # fmt: skip
    return status, d, out, iterations


def _coal(a, Ta, b, Tb):
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.gjk_tolerance = request.epa_tolerance = 1e-9
    placed = [coal.Transform3s(T[:3, :3], T[:3, 3]) for T in (Ta, Tb)]
    return coal.distance(a, placed[0], b, placed[1], request, result)


def _hull(rng, count, scale):
    points = rng.normal(size=(count, 3)) * scale
    return coal.Convex.convexHull(list(points), False, None), points


def _random_pair(seed, count_a, count_b, spread):
    """Two seeded random hulls, packed, the second placed about ``spread`` [m] from the first."""
    rng = np.random.default_rng(seed)
    a, _ = _hull(rng, count_a, rng.uniform(0.01, 0.1, 3))
    b, _ = _hull(rng, count_b, rng.uniform(0.01, 0.1, 3))
    Ta, Tb = _placement(rng, np.zeros(3)), _placement(rng, spread * rng.normal(size=3))
    return a, b, _packed(a, b), Ta, Tb


def _check_witnesses(h, Ta, Tb, d, out, plane_tol=1e-12):
    """``n . (w_b - w_a) = d``, ``|n| = 1``; ``w_a`` (``w_b``) is A's highest (B's lowest) point on ``n``
    (to ``plane_tol`` [m])."""
    wa, wb, n = out
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    assert n @ (wb - wa) == pytest.approx(d, abs=1e-12)
    for g, T, w, sign in ((0, Ta, wa, 1.0), (1, Tb, wb, -1.0)):
        start, count = h.hulls[g, :2]
        world = h.vertices[start : start + count] @ T[:3, :3].T + T[:3, 3]
        assert sign * (n @ w) == pytest.approx(np.max(sign * (world @ n)), abs=plane_tol)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(4, 120),
    st.integers(4, 120),
    st.floats(0.02, 0.4),
)
def test_distances_are_coals_on_random_hulls(seed, count_a, count_b, gap):
    """Random hulls, random placements: SEPARATED with coal's distance (1e-8 m) and valid witnesses, or
    INSIDE or CONTACT where coal finds them touching or overlapping; the scanned support gives the same
    distance."""
    a, b, h, Ta, Tb = _random_pair(seed, count_a, count_b, gap)
    status, d, out, _ = _gjk(h, Ta, Tb)
    want = _coal(a, Ta, b, Tb)
    if status == SEPARATED:
        assert d == pytest.approx(want, abs=1e-8)
        _check_witnesses(h, Ta, Tb, d, out)
        status_scan, d_scan, _, _ = _gjk(h, Ta, Tb, climb=False)
        assert status_scan == SEPARATED and d_scan == pytest.approx(d, abs=1e-12)
    else:
        assert status in (INSIDE, CONTACT) and want <= 1e-6 + 1e-9


def test_boxes_and_hulls_on_parallel_faces():
    """Two boxes face to face (witnesses not unique): coal's distance, and the normal along the gap."""
    a, b = coal.Box(0.2, 0.1, 0.05), coal.Box(0.1, 0.1, 0.1)
    h = _packed(a, b)
    Ta, Tb = np.eye(4), np.eye(4)
    Tb[:3, 3] = [0.0, 0.0, 0.025 + 0.05 + 0.03]
    status, d, out, _ = _gjk(h, Ta, Tb)
    assert status == SEPARATED and d == pytest.approx(0.03, abs=1e-12)
    np.testing.assert_allclose(out[2], [0.0, 0.0, 1.0], atol=1e-12)
    _check_witnesses(h, Ta, Tb, d, out)
    rng = np.random.default_rng(3)
    hull, _ = _hull(rng, 60, np.array([0.05, 0.03, 0.02]))
    h = _packed(a, hull)
    for _ in range(20):
        Ta, Tb = _placement(rng, np.zeros(3)), _placement(rng, 0.3 * rng.normal(size=3))
        status, d, out, _ = _gjk(h, Ta, Tb)
        if status == SEPARATED:
            assert d == pytest.approx(_coal(a, Ta, hull, Tb), abs=1e-8)


def test_overlapping_hulls_are_inside():
    """A hull against a copy of itself shifted by less than its size: INSIDE (for EPA), no distance; on the
    copy itself the simplex meets the origin first: CONTACT (the caller measures it otherwise)."""
    rng = np.random.default_rng(4)
    hull, _ = _hull(rng, 80, np.array([0.05, 0.04, 0.03]))
    h = _packed(hull, hull)
    for shift in (0.0, 0.01, 0.02):
        Ta, Tb = np.eye(4), np.eye(4)
        Tb[:3, 3] = [shift, 0.0, 0.0]
        status, d, _, _ = _gjk(h, Ta, Tb)
        assert status == (CONTACT if shift == 0.0 else INSIDE) and np.isnan(d)
        assert _coal(hull, Ta, hull, Tb) < 0.0


def test_far_pairs_stop_at_a_lower_bound():
    """With ``far`` below the distance GJK stops early, at a lower bound between ``far`` and the distance."""
    rng = np.random.default_rng(5)
    a, _ = _hull(rng, 60, np.array([0.05, 0.04, 0.03]))
    b, _ = _hull(rng, 60, np.array([0.05, 0.04, 0.03]))
    h = _packed(a, b)
    seen = 0
    for _ in range(30):
        Ta, Tb = _placement(rng, np.zeros(3)), _placement(rng, 0.4 * rng.normal(size=3))
        status, d, _, _ = _gjk(h, Ta, Tb)
        if status != SEPARATED or d < 0.1:
            continue
        status, bound, _, _ = _gjk(h, Ta, Tb, far=0.05)
        assert status == FAR and 0.05 < bound <= d + 1e-12
        seen += 1
    assert seen > 0


def test_cube_map_cells_and_directions_agree():
    """Each cell's centre direction falls in that cell; the packed table holds each cell's highest vertex."""
    directions = cube_directions()
    assert [cube_cell(*u) for u in directions] == list(range(len(directions)))
    rng = np.random.default_rng(6)
    hull, _ = _hull(rng, 100, np.array([0.05, 0.04, 0.03]))
    h = _packed(hull)
    heights = h.vertices @ directions.T
    np.testing.assert_array_equal(heights[h.table[0], np.arange(len(directions))], heights.max(axis=0))


def test_which_shapes_are_polytopes():
    """Boxes give their corners; hulls their points and (when large) adjacency; others are left to coal."""
    corners, adjacency = polytope(coal.Box(0.2, 0.1, 0.4))
    assert adjacency is None and corners.shape == (8, 3)
    np.testing.assert_allclose(np.abs(corners), np.tile([0.1, 0.05, 0.2], (8, 1)))
    rng = np.random.default_rng(7)
    big, _ = _hull(rng, 200, np.ones(3))
    points, adjacency = polytope(big)
    assert len(points) > SCAN_VERTICES and adjacency is not None and _usable(adjacency)
    for shape in (coal.Sphere(0.1), coal.Cylinder(0.1, 0.2), coal.Capsule(0.1, 0.2)):
        assert polytope(shape) is None
    swept = coal.Box(0.1, 0.1, 0.1)
    swept.setSweptSphereRadius(0.01)
    assert polytope(swept) is None


def test_adjacency_that_cannot_be_climbed_is_refused():
    """Asymmetric, disconnected or too sparse vertex graphs make the support scan instead."""
    tetra = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
    assert _usable(tetra)
    assert not _usable([[1, 2, 3], [2, 3], [0, 1, 3], [0, 1, 2]])  # too few, asymmetric
    assert not _usable([*tetra, []])  # an isolated vertex
    two = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2], [5, 6, 7], [4, 6, 7], [4, 5, 7], [4, 5, 6]]
    assert not _usable(two)  # disconnected
