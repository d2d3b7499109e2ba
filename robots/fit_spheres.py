"""Fit the control spheres of a robot to its collision geometry: ``python -m robots.fit_spheres [NAME ...]``.

The controller measures clearance with spheres attached to the link frames, stored as stacked arrays. This
module computes them from the collision geometry of the URDF and writes ``robots/data/{name}_spheres.json``;
``--check`` verifies a shipped file without refitting (exit status 1 if a link is not covered).

Which geometry:
    For each collision geometry object of the (reduced) model, the original mesh is read from its file
    with the geometry object's ``meshScale``; boxes, cylinders, spheres and capsules are replaced by points on
    their surface (corners of a box; rings of :data:`RING_POINTS` points for round shapes). The points ``p_g``
    of a geometry object are given in its parent joint's frame by ``placement``; they are brought to the
    coordinates of the link's BODY frame ``f = parentFrame`` by ``p_f = (X_jf)^{-1} X_jg p_g`` with ``X_jf =
    model.frames[f].placement`` (joint-from-frame). A link whose frame hangs on the universe joint (a base
    fixed to the world) gets no spheres: the controller cannot move it. Links that a locked joint welded to
    another (the Panda fingers) keep their own BODY frame and their own spheres.

What is covered:
    The point set ``P`` of a link holds every vertex of its collision geometry and a triangular grid on the
    surface of each object's convex hull, with grid edges no longer than the tolerance ``tau``, so that every
    point of the hull surface lies within ``tau / sqrt(3)`` of ``P``. The spheres ``(c_s, r_s)`` of a link
    cover ``P`` exactly: the coverage error

        e(v) = min_s (|v - c_s| - r_s)

    is ``<= 0`` for ``v`` in ``P`` (after rounding). Since ``e`` is 1-Lipschitz, ``e <= tau / sqrt(3)`` on the
    whole hull surface. The check (and the tests) require ``e(v) <= tau`` on ``P``.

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

    A single minimum enclosing ball is always a candidate fit too. The chosen fit minimises ``max_s (r_s -
    d_in(c_s)) + sphere_cost * S`` (``sphere_cost`` [m] per sphere, default :data:`SPHERE_COST`). Centres are
    rounded to 0.1 mm; each radius is then recomputed from the rounded centre and rounded up to 0.1 mm, so the
    coverage of ``P`` survives rounding.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import metadata

import coal
import numpy as np
import pinocchio as pin
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import cdist

from robots.errors import RobotError
from robots.load import load, names, spheres_file
from robots.robot import Robot, Spheres

TOLERANCE = 0.005
"""Default coverage tolerance ``tau`` [m]."""
MAX_SPHERES = 8
"""Default largest number of spheres on one link."""
SPHERE_COST = 0.004
"""Default price of one more sphere, in bloat [m] it must save."""
RING_POINTS = 64
"""Points per circle when a round primitive is turned into points."""
CANDIDATES = 6000
"""Size of the grid of candidate centres laid over a link's bounding box."""
MARGINS = tuple(1e-3 * m for m in (100, 80, 60, 50, 45, *np.arange(40.0, 9.0, -2.5), 8, 6, 5, 4, 3, 2))
"""Bloat margins ``beta`` [m] tried by the set cover, largest first (the search stops at a failure)."""
SHRINK_ITERATIONS = 20
RECENTRE_ITERATIONS = 10
DECIMALS = 4
"""Rounding of the written centres and radii: 0.1 mm."""


@dataclass(frozen=True)
class LinkGeometry:
    """The collision geometry of one link, in the coordinates of its BODY frame.

    Attributes:
        frame: Pinocchio frame name of the link.
        vertices: vertices of the link's collision geometry [m], shape ``(V, 3)``.
        points: the point set ``P`` that the spheres must cover (vertices and hull-surface grid) [m],
            shape ``(N, 3)``.
        hulls: half-space form ``A x + b <= 0`` of each object's convex hull, each of shape ``(F, 4)``.

    """

    frame: str
    vertices: np.ndarray
    points: np.ndarray
    hulls: tuple[np.ndarray, ...]

    def depth(self, x: np.ndarray) -> np.ndarray:
        """Return the depth ``d_in(x) = max_h min_f -(A_hf x + b_hf)`` [m] of points ``x`` (shape ``(M, 3)``).

        For ``x`` inside hull ``h``, the ball of radius ``d_in(x)`` around ``x`` lies in the solid, so a
        sphere ``(x, r)`` sticks out of the link by at most ``r - d_in(x)``. Negative outside every hull.
        """
        depth = np.full(len(x), -np.inf)
        for hull in self.hulls:
            depth = np.maximum(depth, np.min(-(x @ hull[:, :3].T + hull[:, 3]), axis=1))
        return depth


# ----------------------------------------------------------------------------------------------------
# Geometry -> points


def _fibonacci_directions(count: int) -> np.ndarray:
    """Return ``count`` nearly uniform unit vectors (Fibonacci lattice), shape ``(count, 3)``."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    rho = np.sqrt(1.0 - z**2)
    return np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])


def _ring(radius: float, z: float) -> np.ndarray:
    angle = 2.0 * math.pi * np.arange(RING_POINTS) / RING_POINTS
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(RING_POINTS, z)])


def _geometry_vertices(geometry: pin.GeometryObject) -> np.ndarray:
    """Return the vertices of one collision object in its own coordinates [m], shape ``(V, 3)``.

    Meshes are read from their file (scaled by ``meshScale``); primitives become points on their surface.

    Raises:
        RobotError: for a geometry type this module does not know (the message lists the known ones).

    """
    shape = geometry.geometry
    if isinstance(shape, coal.Box):
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return corners * np.asarray(shape.halfSide)
    if isinstance(shape, coal.Cylinder):
        return np.vstack([_ring(shape.radius, -shape.halfLength), _ring(shape.radius, shape.halfLength)])
    if isinstance(shape, coal.Sphere):
        return shape.radius * _fibonacci_directions(4 * RING_POINTS)
    if isinstance(shape, coal.Capsule):
        cap = shape.radius * _fibonacci_directions(4 * RING_POINTS)
        offset = np.where(cap[:, 2:] >= 0.0, shape.halfLength, -shape.halfLength)
        return cap + np.column_stack([np.zeros((len(cap), 2)), offset])
    if isinstance(shape, coal.ConvexBase | coal.BVHModelBase):
        if geometry.meshPath and not geometry.meshPath.isupper():
            mesh = coal.MeshLoader().load(geometry.meshPath, np.asarray(geometry.meshScale, dtype=float))
            return np.array(mesh.vertices(), dtype=float)
        if isinstance(shape, coal.ConvexBase):
            return np.array(shape.points(), dtype=float) * np.asarray(geometry.meshScale)
    known = "Box, Cylinder, Sphere, Capsule, Convex/mesh"
    raise RobotError(
        f"collision object {geometry.name!r} has type {type(shape).__name__}; known types: {known}"
    )


def _triangle_grid(a: np.ndarray, b: np.ndarray, c: np.ndarray, spacing: float) -> np.ndarray:
    """Return points on the triangle ``abc`` (``ab`` its longest edge) in rows parallel to ``ab``.

    Rows are at most ``spacing`` apart and so are the points of a row, so that every point of the triangle
    lies within ``sqrt(5)/2 * spacing`` of one of them.
    """
    length = float(np.linalg.norm(b - a))
    height = 2.0 * _triangle_area(a, b, c) / max(length, 1e-12)
    rows = max(1, math.ceil(height / spacing - 1e-9))
    chunks = []
    for j in range(rows + 1):
        t = j / rows
        p, q = a + t * (c - a), b + t * (c - b)
        count = max(1, math.ceil((1.0 - t) * length / spacing - 1e-9))
        chunks.append(p + np.linspace(0.0, 1.0, count + 1)[:, None] * (q - p))
    return np.vstack(chunks)


def _triangle_area(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return 0.5 * float(np.linalg.norm(np.cross(b - a, c - a)))


def _surface_grid(vertices: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Return a grid on the convex hull surface of ``vertices`` and the hull's planes ``(F, 4)``."""
    try:
        hull = ConvexHull(vertices)
    except QhullError:  # flat or degenerate: the vertices alone
        return vertices, None
    chunks = []
    for triangle in vertices[hull.simplices]:
        edges = np.linalg.norm(triangle - np.roll(triangle, -1, axis=0), axis=1)  # edge i: vertex i -> i + 1
        i = int(np.argmax(edges))
        a, b, c = triangle[i], triangle[(i + 1) % 3], triangle[(i + 2) % 3]
        chunks.append(_triangle_grid(a, b, c, spacing))
    return np.vstack(chunks), hull.equations


def link_geometry(robot: Robot, tolerance: float = TOLERANCE) -> dict[str, LinkGeometry]:
    """Collect the collision geometry of every movable link, in its BODY frame's coordinates.

    Args:
        robot: a loaded robot.
        tolerance: coverage tolerance ``tau`` [m]; the hull-surface grid has edges no longer than it.

    Returns:
        One entry per link frame, in model frame order; links fixed to the world are left out.

    """
    model = robot.model
    grouped: dict[int, list[pin.GeometryObject]] = {}
    for geometry in robot.collision_model.geometryObjects:
        if model.frames[geometry.parentFrame].parentJoint == 0:  # fixed to the world: never moves
            continue
        grouped.setdefault(geometry.parentFrame, []).append(geometry)
    links = {}
    for frame_id in sorted(grouped):
        frame = model.frames[frame_id]
        frame_from_joint = frame.placement.inverse()
        vertices, points, hulls = [], [], []
        for geometry in grouped[frame_id]:
            local = _geometry_vertices(geometry)
            transform = frame_from_joint * geometry.placement
            in_frame = local @ transform.rotation.T + transform.translation
            grid, planes = _surface_grid(in_frame, 0.5 * tolerance)
            vertices.append(in_frame)
            points.extend([in_frame, grid])
            if planes is not None:
                hulls.append(planes)
        all_points = np.unique(np.round(np.vstack(points), 12), axis=0)
        links[frame.name] = LinkGeometry(frame.name, np.vstack(vertices), all_points, tuple(hulls))
    return links


# ----------------------------------------------------------------------------------------------------
# Fitting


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


def coverage_errors(links: dict[str, LinkGeometry], spheres: Spheres) -> dict[str, float]:
    """Return the largest coverage error ``max_v min_s (|v - c_s| - r_s)`` [m] of each link's point set.

    A link without spheres has error ``inf``.
    """
    frames = np.array(spheres.frames)
    errors = {}
    for name, link in links.items():
        mask = frames == name
        if not np.any(mask):
            errors[name] = math.inf
            continue
        distance = cdist(link.points, spheres.centers[mask])
        errors[name] = float(np.max(np.min(distance - spheres.radii[mask][None], axis=1)))
    return errors


def fit(
    robot: Robot,
    tolerance: float = TOLERANCE,
    max_spheres: int = MAX_SPHERES,
    sphere_cost: float = SPHERE_COST,
) -> dict:
    """Fit the control spheres of ``robot`` and return the JSON document (nothing is written).

    Args:
        robot: a loaded robot.
        tolerance: coverage tolerance ``tau`` [m].
        max_spheres: largest number of spheres on one link.
        sphere_cost: bloat [m] that one more sphere must save to be worth it.

    Returns:
        ``{"robot", "tolerance_m", "source", "spheres": [{"frame", "center", "radius"}, ...]}``.

    """
    rows = []
    for name, link in link_geometry(robot, tolerance).items():
        centers, radii, _ = fit_link(link, tolerance, max_spheres, sphere_cost)
        rows.extend(
            {"frame": name, "center": [float(x) for x in c], "radius": float(r)}
            for c, r in zip(centers, radii, strict=True)
        )
    version = metadata.version("example-robot-data")
    source = (
        f"python -m robots.fit_spheres {robot.name} --tolerance {tolerance:g} --max-spheres {max_spheres} "
        f"--sphere-cost {sphere_cost:g}; collision geometry of {robot.urdf_path.name} from "
        f"example-robot-data {version}"
    )
    return {"robot": robot.name, "tolerance_m": tolerance, "source": source, "spheres": rows}


def spheres_from_document(robot: Robot, document: dict) -> Spheres:
    """Return the :class:`~robots.robot.Spheres` of a JSON document produced by :func:`fit`."""
    rows = document["spheres"]
    frames = tuple(row["frame"] for row in rows)
    return Spheres(
        frames,
        np.array([robot.model.getFrameId(f, pin.BODY) for f in frames], dtype=int),
        np.array([row["center"] for row in rows], dtype=float).reshape(-1, 3),
        np.array([row["radius"] for row in rows], dtype=float),
    )


def dumps(document: dict) -> str:
    """Serialize a document the way the shipped files are written (sorted keys, one sphere a line)."""
    head = {key: value for key, value in document.items() if key != "spheres"}
    lines = [json.dumps(row, sort_keys=True) for row in document["spheres"]]
    text = json.dumps(head, sort_keys=True, indent=2)[:-2]
    return text + ',\n  "spheres": [\n    ' + ",\n    ".join(lines) + "\n  ]\n}\n"


# ----------------------------------------------------------------------------------------------------
# Command line


def _table(robot: Robot, links: dict[str, LinkGeometry], spheres: Spheres) -> str:
    errors = coverage_errors(links, spheres)
    frames = np.array(spheres.frames)
    lines = [
        f"{robot.name}: {len(spheres)} spheres",
        f"  {'link':<22}{'spheres':>8}{'error [mm]':>12}{'bloat [mm]':>12}",
    ]
    for name, link in links.items():
        mask = frames == name
        grow = bloat_bound(link, spheres.centers[mask], spheres.radii[mask]) if np.any(mask) else math.nan
        lines.append(f"  {name:<22}{int(mask.sum()):>8}{1e3 * errors[name]:>12.2f}{1e3 * grow:>12.1f}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser of ``python -m robots.fit_spheres``."""
    parser = argparse.ArgumentParser(prog="python -m robots.fit_spheres", description=__doc__.splitlines()[0])
    parser.add_argument(
        "names", nargs="*", metavar="NAME", help=f"robots (default: all of {', '.join(names())})"
    )
    parser.add_argument("--tolerance", type=float, default=TOLERANCE, help="coverage tolerance [m]")
    parser.add_argument(
        "--max-spheres", type=int, default=MAX_SPHERES, help="largest number of spheres a link"
    )
    parser.add_argument("--sphere-cost", type=float, default=SPHERE_COST, help="bloat [m] a sphere must save")
    parser.add_argument("--check", action="store_true", help="verify the shipped files, fit nothing")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Fit (or with ``--check`` verify) the control spheres of the named robots; return the exit status."""
    args = build_parser().parse_args(argv)
    status = 0
    for name in args.names or names():
        robot = load(name)
        if args.check:
            document = json.loads(spheres_file(name).read_text())
            tolerance = float(document.get("tolerance_m", args.tolerance))
            links = link_geometry(robot, tolerance)
            spheres = spheres_from_document(robot, document)
            failed = [link for link, error in coverage_errors(links, spheres).items() if error > tolerance]
            print(_table(robot, links, spheres))
            if failed:
                print(f"  NOT COVERED within {1e3 * tolerance:g} mm: {', '.join(failed)}")
                status = 1
            else:
                print(f"  ok: every link covered within {1e3 * tolerance:g} mm")
            continue
        document = fit(robot, args.tolerance, args.max_spheres, args.sphere_cost)
        file = spheres_file(name)
        with open(str(file), "w") as stream:
            stream.write(dumps(document))
        print(_table(robot, link_geometry(robot, args.tolerance), spheres_from_document(robot, document)))
        print(f"  wrote {file.name}")
    return status


if __name__ == "__main__":
    sys.exit(main())
