"""Fit the control spheres of a robot to its collision geometry: ``python -m robots.fit_spheres [NAME ...]``.

The controller measures clearance with spheres attached to the link frames, stored as stacked arrays. This
command fits them (:mod:`robots.sphere_geometry` says what is covered, :mod:`robots.sphere_fit` how) and
writes the packaged file ``robots/data/{name}_spheres.json`` of each registered robot; ``--check`` verifies a
shipped file without refitting (exit status 1 if a link is not covered). Robots without a packaged file, and
robots loaded from a URDF path, are fitted on first load and cached in the user cache folder instead
(:mod:`robots.sphere_cache`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from importlib import metadata

import numpy as np

from robots.load import load, names, spheres_file
from robots.robot import Robot, Spheres
from robots.sphere_fit import MAX_SPHERES, SPHERE_COST, FitParameters, bloat_bound, fit_link, fit_robot
from robots.sphere_geometry import TOLERANCE, LinkGeometry, coverage_errors, link_geometry

__all__ = [
    "MAX_SPHERES",
    "SPHERE_COST",
    "TOLERANCE",
    "FitParameters",
    "LinkGeometry",
    "bloat_bound",
    "coverage_errors",
    "dumps",
    "fit",
    "fit_link",
    "fit_robot",
    "link_geometry",
    "main",
    "spheres_from_document",
]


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
        np.array([robot.model.getFrameId(f) for f in frames], dtype=int),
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
