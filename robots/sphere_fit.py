"""Fit control spheres to a link's point set (:mod:`robots.sphere_geometry`) with as little bloat as possible.

How the spheres are fitted (deterministic: no random numbers, ties go to the first index):
    The depth ``d_in(c)`` of a point inside the solid (the union of the objects' hulls) is its distance to the
    nearest face of a hull that contains it; a sphere ``(c, r)`` then sticks out of the link by at most its
    bloat ``r - d_in(c)``, the clearance that the controller gives away. Candidate centres are a grid of about
    :data:`CANDIDATES` points over the link's bounding box, kept where ``d_in > 0.1 mm``. The fit runs on one
    point of ``P`` per voxel of side ``2 tau``. For each margin ``beta`` of :data:`MARGINS`, largest first:

    1. Greedy set cover: candidate ``c`` covers ``p`` if ``|p - c| <= d_in(c) + beta``; take the candidate
       covering the most uncovered points until all are covered (give up beyond ``max_spheres``, and stop
       trying smaller margins).
    2. Recentre (k-centre style): each point goes to the sphere needing the least margin, each centre moves
       to the candidate that covers its own points with the least margin; repeat while centres move.
    3. Radii: cover every point of the full ``P``, then shrink: each point goes to the covering sphere where
       it sticks out least and each radius becomes the largest distance of its points (no radius grows;
       empty spheres are dropped).

    A single minimum enclosing ball is always a candidate fit too. Every fit covers ``P`` exactly, so the
    coverage bound of :mod:`robots.sphere_geometry` holds whatever the count; the count is what the bloat
    pays for. The chosen fit minimises ``max_s (r_s - d_in(c_s)) + sphere_cost * S`` (``sphere_cost`` [m] per
    sphere, default :data:`SPHERE_COST`): the fewest spheres whose bloat is within ``sphere_cost`` per sphere
    of the best. Centres are rounded to 0.1 mm; each radius is then recomputed from the rounded centre and
    rounded up to 0.1 mm, so the coverage of ``P`` survives rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import cdist

from robots.robot import Robot, Spheres
from robots.sphere_geometry import TOLERANCE, LinkGeometry, link_geometry

MAX_SPHERES = 8
"""Default largest number of spheres on one link."""
SPHERE_COST = 0.004
"""Default price of one more sphere, in bloat [m] it must save."""
CANDIDATES = 6000
"""Size of the grid of candidate centres laid over a link's bounding box."""
MARGINS = tuple(1e-3 * m for m in (100, 80, 60, 50, 45, *np.arange(40.0, 9.0, -2.5), 8, 6, 5, 4, 3, 2))
"""Bloat margins ``beta`` [m] tried by the set cover, largest first (the search stops at a failure)."""
SHRINK_ITERATIONS = 20
RECENTRE_ITERATIONS = 10
DECIMALS = 4
"""Rounding of the written centres and radii: 0.1 mm."""


def _enclosing_ball(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Return a (near) minimum enclosing ball of ``points``: its centre and the exact covering radius."""
    candidates = points
    if len(points) > 4:
        try:
            candidates = points[ConvexHull(points).vertices]
        except QhullError:
            candidates = points
    lo, hi = candidates.min(axis=0), candidates.max(axis=0)
    start = 0.5 * (lo + hi)
    scale = max(float(np.max(hi - lo)), 1e-6)
    local = (candidates - start) / scale
    x0 = np.append(np.zeros(3), np.max(np.sum(local**2, axis=1)))
    result = minimize(
        lambda x: x[3],
        x0,
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": lambda x: x[3] - np.sum((local - x[:3]) ** 2, axis=1)}],
        options={"ftol": 1e-12, "maxiter": 200},
    )
    center = start + scale * (result.x[:3] if np.all(np.isfinite(result.x)) else x0[:3])
    return center, float(np.sqrt(np.max(np.sum((points - center) ** 2, axis=1))))


def _voxel_subset(points: np.ndarray, size: float) -> np.ndarray:
    """Return one point per cubic voxel of side ``size`` (the first in lexicographic order)."""
    _, first = np.unique(np.floor(points / size).astype(np.int64), axis=0, return_index=True)
    return points[np.sort(first)]


def _candidates(link: LinkGeometry, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Return candidate centres on a grid inside the link's solid and their depth ``d_in`` [m]."""
    lo, hi = link.vertices.min(axis=0), link.vertices.max(axis=0)
    extent = np.maximum(hi - lo, 1e-4)
    step = float(np.prod(extent) / count) ** (1.0 / 3.0)
    cells = np.maximum(1, np.round(extent / step)).astype(int)
    axes = [
        lo[i] + (np.arange(cells[i]) + 0.5) * extent[i] / cells[i] for i in range(3)
    ]  # centred in the box
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    depth = link.depth(grid)
    keep = depth > 10.0**-DECIMALS
    return grid[keep], depth[keep]


def _greedy_cover(needed: np.ndarray, margin: float, max_spheres: int) -> list[int] | None:
    """Greedy set cover: candidate ``c`` covers point ``p`` if ``needed[p, c] = |p - c| - d_in(c) <= margin``.

    Returns the chosen candidate indices, or ``None`` if more than ``max_spheres`` are needed.
    """
    covers = needed <= margin
    uncovered = np.ones(needed.shape[0], dtype=bool)
    chosen: list[int] = []
    while uncovered.any():
        if len(chosen) == max_spheres:
            return None
        gain = np.count_nonzero(covers[uncovered], axis=0)
        best = int(np.argmax(gain))  # the first of equal gains: deterministic
        if gain[best] == 0:
            return None
        chosen.append(best)
        uncovered &= ~covers[:, best]
    return chosen


def _recentre(needed: np.ndarray, chosen: list[int]) -> list[int]:
    """Move each chosen centre to the candidate that covers its own points with the least bloat.

    Each point goes to the chosen sphere that needs the least margin ``needed[p, c]``; each sphere's centre
    then moves to ``argmin_c max_{p in cluster} needed[p, c]``. Neither step raises the largest margin needed.
    """
    for _ in range(RECENTRE_ITERATIONS):
        owner = np.argmin(needed[:, chosen], axis=1)
        moved = [int(np.argmin(needed[owner == s].max(axis=0))) for s in np.unique(owner)]
        if moved == chosen:
            break
        chosen = moved
    return chosen


def _shrink(
    points: np.ndarray, centers: np.ndarray, radii: np.ndarray, depth: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Shrink the spheres: each point moves to the covering sphere where it sticks out least.

    A point ``p`` covered by spheres ``S_p`` goes to ``argmin_{s in S_p} (|p - c_s| - d_in(c_s))``; each
    radius becomes the largest distance of its points. Points only move between spheres that cover them, so no
    radius grows; a sphere left without points is dropped.
    """
    for _ in range(SHRINK_ITERATIONS):
        distance = cdist(points, centers)
        covers = distance <= radii[None] + 1e-12
        owner = np.argmin(np.where(covers, distance - depth[None], np.inf), axis=1)
        used = np.unique(owner)
        new = np.array([distance[owner == s, s].max() for s in used])
        if len(used) == len(radii) and np.allclose(new, radii, rtol=0.0, atol=1e-12):
            break
        centers, radii, depth = centers[used], new, depth[used]
    return centers, radii


def _cover_all(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Grow radii (least first) until every point is covered: each point goes to its least-violated sphere."""
    distance = cdist(points, centers)
    owner = np.argmin(distance - radii[None], axis=1)
    need = np.zeros(len(radii))
    np.maximum.at(need, owner, distance[np.arange(len(points)), owner])
    return np.maximum(radii, need)


def _rounded(points: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Round centres to 0.1 mm and radii up to 0.1 mm, keeping every point covered."""
    step = 10.0**-DECIMALS
    centers = np.round(centers, DECIMALS)
    radii = _cover_all(points, centers, radii)
    radii = np.ceil(np.round(radii / step, 6)) * step
    return centers, np.round(radii, DECIMALS)


def fit_link(
    link: LinkGeometry,
    tolerance: float = TOLERANCE,
    max_spheres: int = MAX_SPHERES,
    sphere_cost: float = SPHERE_COST,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Fit the spheres of one link (see the module docstring for the method).

    Args:
        link: the link's geometry.
        tolerance: coverage tolerance ``tau`` [m] (the fit runs on one point per voxel of this side).
        max_spheres: largest number of spheres.
        sphere_cost: bloat [m] that one more sphere must save to be worth it.

    Returns:
        Centres (shape ``(S, 3)``) and radii (shape ``(S,)``) [m], rounded and sorted, and the bloat bound
        ``max_s (r_s - d_in(c_s))`` [m].

    """
    sample = _voxel_subset(link.points, 2.0 * tolerance)
    grid, depth = _candidates(link, CANDIDATES)
    needed = cdist(sample, grid) - depth[None]  # (points, candidates)
    center, radius = _enclosing_ball(link.points)
    fits = [(np.array([center]), np.array([radius]))]  # one sphere always fits
    for margin in MARGINS:
        chosen = _greedy_cover(needed, margin, max_spheres)
        if chosen is None:
            break
        chosen = _recentre(needed, chosen)
        centers, depths = grid[chosen], depth[chosen]
        radii = _cover_all(link.points, centers, depths + needed[:, chosen].min(axis=1).max())
        fits.append(_shrink(link.points, centers, radii, depths))
    best = None
    for centers, radii in fits:
        centers, radii = _rounded(link.points, centers, radii)
        grow = bloat_bound(link, centers, radii)
        score = grow + sphere_cost * len(radii)
        if best is None or score < best[0] - 1e-9:
            best = (score, centers, radii, grow)
    _, centers, radii, grow = best
    order = np.lexsort((centers[:, 2], centers[:, 1], centers[:, 0]))
    return centers[order], radii[order], grow


def bloat_bound(link: LinkGeometry, centers: np.ndarray, radii: np.ndarray) -> float:
    """Return ``max_s (r_s - d_in(c_s))`` [m]: no point of the spheres is farther than this from the link."""
    return float(np.max(radii - link.depth(centers)))


@dataclass(frozen=True)
class FitParameters:
    """The parameters of a sphere fit (part of the cache key of fitted spheres).

    Attributes:
        tolerance: coverage tolerance ``tau`` [m].
        max_spheres: largest number of spheres on one link.
        sphere_cost: bloat [m] that one more sphere must save to be worth it.

    """

    tolerance: float = TOLERANCE
    max_spheres: int = MAX_SPHERES
    sphere_cost: float = SPHERE_COST


def fit_robot(robot: Robot, parameters: FitParameters = FitParameters()) -> Spheres:
    """Fit the control spheres of every movable link of ``robot`` (in model frame order)."""
    frames, centers, radii = [], [], []
    for name, link in link_geometry(robot, parameters.tolerance).items():
        c, r, _ = fit_link(link, parameters.tolerance, parameters.max_spheres, parameters.sphere_cost)
        frames.extend([name] * len(r))
        centers.append(c)
        radii.append(r)
    model = robot.model
    return Spheres(
        tuple(frames),
        np.array([model.getFrameId(f) for f in frames], dtype=int),
        np.vstack(centers).reshape(-1, 3) if centers else np.zeros((0, 3)),
        np.concatenate(radii) if radii else np.zeros(0),
    )
