"""The compiled EPA penetration of overlapping polytopes, against coal's signed distance."""

from __future__ import annotations

import coal
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rmp.kernels.epa import CONVERGED, FAILED, epa_penetration
from rmp.kernels.gjk import CONTACT, INSIDE, gjk_distance
from tests.rmp.kernels.test_gjk import _check_witnesses, _hull, _packed, _random_pair


def _penetration(h, Ta, Tb):
    """GJK, then EPA from its tetrahedron: ``(gjk status, epa status, signed distance, out)``."""
    work, index, out = np.zeros((4, 10)), np.zeros((2, 4), dtype=np.int64), np.zeros((3, 3))
    status, _, _ = gjk_distance(
        h.vertices, h.neighbours, h.offsets, h.hulls, h.table, 0, Ta, 1, Tb, Tb[:3, 3] - Ta[:3, 3], 1e-6,
        np.inf, 1e-10, out, work, index,
    )  # fmt: skip
    if status != INSIDE:
        return status, None, None, out
    result, d, _ = epa_penetration(
        h.vertices, h.neighbours, h.offsets, h.hulls, h.table, 0, Ta, 1, Tb, work, index, 1e-9, out
    )
    return status, result, d, out


def _coal_result(a, Ta, b, Tb):
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.gjk_tolerance = request.epa_tolerance = 1e-9
    placed = [coal.Transform3s(T[:3, :3], T[:3, 3]) for T in (Ta, Tb)]
    coal.distance(a, placed[0], b, placed[1], request, result)
    return result


def _check(h, a, Ta, b, Tb, d, out):
    """coal's depth and normal; ``w_b - w_a = d n``; the witnesses on the hulls' support planes along n."""
    want = _coal_result(a, Ta, b, Tb)
    assert d == pytest.approx(want.min_distance, abs=1e-9)
    wa, wb, n = out
    np.testing.assert_allclose(n, want.normal, atol=1e-6)
    np.testing.assert_allclose(wb - wa, d * n, atol=1e-12)
    np.testing.assert_allclose(wb - wa, want.getNearestPoint2() - want.getNearestPoint1(), atol=1e-8)
    _check_witnesses(h, Ta, Tb, d, out, plane_tol=1e-9)  # to EPA's tolerance


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(4, 120), st.integers(4, 120), st.floats(0.0, 0.06))
def test_penetrations_are_coals_on_random_hulls(seed, count_a, count_b, shift):
    a, b, h, Ta, Tb = _random_pair(seed, count_a, count_b, shift)
    status, result, d, out = _penetration(h, Ta, Tb)
    if status != INSIDE:
        return
    assert result == CONVERGED and d < 0.0
    _check(h, a, Ta, b, Tb, d, out)


def test_overlapping_copies_and_boxes():
    """A hull in a shifted copy of itself, a box in a hull, two boxes face into face (depth along z)."""
    rng = np.random.default_rng(7)
    hull, _ = _hull(rng, 80, np.array([0.05, 0.04, 0.03]))
    box, other = coal.Box(0.2, 0.1, 0.05), coal.Box(0.1, 0.1, 0.1)
    cases = [(hull, hull, [0.01, 0.0, 0.0]), (hull, hull, [0.02, 0.01, 0.0]), (box, hull, [0.01, 0.0, 0.0])]
    cases.append((box, other, [0.013, -0.004, 0.065]))
    for a, b, offset in cases:
        h = _packed(a, b)
        Ta, Tb = np.eye(4), np.eye(4)
        Tb[:3, 3] = offset
        status, result, d, out = _penetration(h, Ta, Tb)
        assert status == INSIDE and result == CONVERGED
        _check(h, a, Ta, b, Tb, d, out)
    assert d == pytest.approx(-0.01, abs=1e-12)
    np.testing.assert_allclose(out[2], [0.0, 0.0, 1.0], atol=1e-12)


def test_a_simplex_through_the_origin_is_left_to_the_caller():
    """Coincident copies: GJK's simplex meets the origin before it encloses it (CONTACT, no EPA start)."""
    rng = np.random.default_rng(7)
    hull, _ = _hull(rng, 80, np.array([0.05, 0.04, 0.03]))
    status, result, _, _ = _penetration(_packed(hull, hull), np.eye(4), np.eye(4))
    assert status == CONTACT and result is None


def test_a_flat_start_fails_cleanly():
    """A degenerate tetrahedron (four points on a plane) is refused, not turned into a depth."""
    h = _packed(coal.Box(0.1, 0.1, 0.1), coal.Box(0.1, 0.1, 0.1))
    work = np.zeros((4, 10))
    work[:4, 0:2] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
    result, d, _ = epa_penetration(
        h.vertices, h.neighbours, h.offsets, h.hulls, h.table, 0, np.eye(4), 1, np.eye(4), work,
        np.zeros((2, 4), dtype=np.int64), 1e-9, np.zeros((3, 3)),
    )  # fmt: skip
    assert result == FAILED and np.isnan(d)
