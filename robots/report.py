"""What ``rmp robot show`` prints: a robot's joints, limits, tool frame, spheres and self-collision pairs."""

from __future__ import annotations

import math

import numpy as np

from robots.robot import Robot
from robots.sphere_geometry import TOLERANCE, coverage_errors, link_geometry


def coverage(robot: Robot, tolerance: float = TOLERANCE) -> dict[str, float]:
    """Largest coverage error [m] of each movable link's collision geometry by its spheres (``inf``: none)."""
    return coverage_errors(link_geometry(robot, tolerance), robot.spheres)


def summary(robot: Robot) -> dict:
    """Return the facts ``rmp robot show`` prints, as plain JSON-able values (limits in SI units)."""
    errors = coverage(robot)
    finite = [e for e in errors.values() if math.isfinite(e)]
    joints = [
        {
            "name": name,
            "lower": float(robot.q_min[i]),
            "upper": float(robot.q_max[i]),
            "velocity": float(robot.v_max[i]),
            "acceleration": float(robot.a_max[i]),
            "effort": float(robot.tau_max[i]),
            "home": float(robot.home[i]),
            "continuous": name in robot.continuous_joints,
        }
        for i, name in enumerate(robot.joint_names)
    ]
    return {
        "name": robot.name,
        "source": robot.source or robot.name,
        "urdf": str(robot.urdf_path),
        "srdf": str(robot.srdf_path) if robot.srdf_path else None,
        "lula": str(robot.lula_path) if robot.lula_path else None,
        "nq": robot.nq,
        "nv": robot.nv,
        "joints": joints,
        "locked": dict(robot.locked),
        "ee_frame": robot.ee_frame,
        "spheres": len(robot.spheres),
        "spheres_origin": robot.spheres_origin,
        "coverage_error_m": max(finite) if finite else None,
        "links_without_spheres": sorted(link for link, e in errors.items() if not math.isfinite(e)),
        "self_collision_pairs": [list(pair) for pair in robot.self_collision_pairs],
        "dropped_pairs": [list(row) for row in robot.dropped_pairs],
    }


def text(facts: dict) -> str:
    """Format :func:`summary` for a terminal."""
    lines = [
        f"{facts['name']}: {facts['nv']} joints, tool frame {facts['ee_frame']!r}",
        f"  urdf  {facts['urdf']}",
    ]
    lines += [f"  {key:<5} {facts[key]}" for key in ("srdf", "lula") if facts[key]]
    lines.append(
        f"  {'joint':<24}{'lower':>9}{'upper':>9}{'v_max':>8}{'a_max':>8}{'home':>9}   [rad, rad/s, rad/s^2]"
    )
    for joint in facts["joints"]:
        lines.append(
            f"  {joint['name']:<24}{joint['lower']:>9.3f}{joint['upper']:>9.3f}{joint['velocity']:>8.2f}"
            f"{joint['acceleration']:>8.1f}{joint['home']:>9.3f}"
            + ("   continuous" if joint["continuous"] else "")
        )
    for name, value in facts["locked"].items():
        lines.append(f"  locked {name} = {value:g}")
    error = facts["coverage_error_m"]
    shown = "n/a" if error is None else f"{1e3 * error:.2f} mm"
    lines.append(f"  spheres: {facts['spheres']} ({facts['spheres_origin']}), coverage error {shown}")
    if facts["links_without_spheres"]:
        lines.append(f"  links without spheres: {', '.join(facts['links_without_spheres'])}")
    pairs = facts["self_collision_pairs"]
    lines.append(f"  self-collision pairs: {len(pairs)}")
    lines += [f"    {a} - {b}" for a, b in pairs]
    if facts["dropped_pairs"]:
        lines.append(f"  dropped pairs: {len(facts['dropped_pairs'])}")
        lines += [f"    {a} - {b}: {reason}" for a, b, reason in facts["dropped_pairs"]]
    return "\n".join(lines)


def max_coverage_error(robot: Robot) -> float:
    """The largest coverage error [m] over the links that have spheres (``nan`` if none has)."""
    finite = [e for e in coverage(robot).values() if math.isfinite(e)]
    return max(finite) if finite else float(np.nan)
