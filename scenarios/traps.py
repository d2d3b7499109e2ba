"""Trap suites: the target sits behind a wall on the straight path, and the methods compared on them.

``traps`` (registered in :data:`scenarios.suite.GENERATORS`) alternates two kinds, on any arm
(``--robot``; the dimensions scale with the arm's reach, :func:`trap_frame`, and the target sits at about
0.7 of the reach from the shoulder, so that the arm's body, not only its tool, has a way around the wall;
Panda-sized below):

- *symmetric* (even ``i``): a wall (a thin box, half width 0.15-0.17 m) stands across the straight path from
  the start tool position to the target, which sits 0.15-0.18 m behind it; both ways around are open;
- *asymmetric* (odd ``i``): the same wall plus a side wall on one side (alternating between the two sides),
  running from the wall's end back toward the robot, so that side is a dead end: a way around chosen in
  advance fails about half the time.

Scenario ``i`` depends only on ``(seed, i)``; a draw whose obstacles come closer than 2 cm to the robot's
control spheres at the start is drawn again. Whether a collision-free way exists is the planner's to say
(:mod:`scenarios.planner`; ``--compare`` reports it per scenario and counts success over the feasible ones).

:data:`METHODS` are the ways of resolving them that ``rmp bench suite traps --compare`` reports: the
deterministic resolver; the same exploration (the :class:`~rmp.leaves.Detour` leaf's bimodal proposal) sampled
once per step with no barycenter; a deterministic detour that always turns the same way; the Wasserstein
resolver with each output rule; and variants of the proposals: the tool's four ways (over and under too),
the body points' proposals (:class:`~rmp.leaves.BodyDetour`), both together
(``wasserstein-sample-4way-body``), and those with joint-space posture proposals
(:class:`~rmp.leaves.PostureProposal`, ``wasserstein-sample-4way-body-posture``).
"""

from __future__ import annotations

import functools

import numpy as np

from rmp.geometry import Box
from scenarios.generators import generator, start_clearance
from scenarios.generators import robot_geometry as _robot_geometry
from scenarios.obstacles import rpy_matrix
from scenarios.reach import reach_estimate
from scenarios.robot_source import label, load_robot, slug
from scenarios.schema import RobotFile, Scenario

#: method name -> (resolver, resolver parameters, proposal leaf tables: name -> overrides, or None for none)
METHODS: dict[str, tuple[str, dict, dict | None]] = {
    "deterministic": ("deterministic", {}, None),
    "noise-no-barycenter": ("sampled", {}, {"detour_rmp": {}}),
    "fixed-side-detour": ("deterministic", {}, {"detour_rmp": {"side": 1}}),
    "wasserstein-mean": ("wasserstein", {"output": "mean"}, {"detour_rmp": {}}),
    "wasserstein-sample": ("wasserstein", {"output": "sample"}, {"detour_rmp": {}}),
    "wasserstein-mode": ("wasserstein", {"output": "mode"}, {"detour_rmp": {}}),
    "wasserstein-sample-4way": ("wasserstein", {"output": "sample"}, {"detour_rmp": {"ways": 4}}),
    "wasserstein-sample-body": (
        "wasserstein",
        {"output": "sample"},
        {"detour_rmp": {}, "body_detour_rmp": {"ways": 2}},
    ),
    "wasserstein-sample-4way-body": (
        "wasserstein",
        {"output": "sample"},
        {"detour_rmp": {"ways": 4}, "body_detour_rmp": {"ways": 2}},
    ),
    "wasserstein-sample-4way-body-posture": (
        "wasserstein",
        {"output": "sample"},
        {"detour_rmp": {"ways": 4}, "body_detour_rmp": {"ways": 2}, "posture_rmp": {}},
    ),
}

#: the proposal leaves that :func:`with_method` sets per method
PROPOSALS = ("detour_rmp", "body_detour_rmp", "posture_rmp")


#: the Panda's reach [m] from its shoulder (:func:`arm_reach`): the trap dimensions below are Panda-sized
#: (``ell = 1``) and every arm scales them by ``ell = reach / REFERENCE_REACH_M``
REFERENCE_REACH_M = 0.947
#: the target's distance from the shoulder, as a share of the arm's reach: far enough in that the arm can
#: still bend its body around the wall (at the edge of its reach it would have to pass straight through)
TARGET_REACH_SHARE = (0.66, 0.72)
REACH_SAMPLES = 2000


@functools.cache
def arm_reach(robot: str | RobotFile) -> tuple[np.ndarray, float]:
    """``(shoulder (3,), reach [m])``: the largest tool distance from the shoulder over seeded configurations.

    :data:`REACH_SAMPLES` configurations drawn uniformly within the joint limits (seed 0, continuous joints
    over one turn); the shoulder is :func:`scenarios.reach.reach_estimate`'s. A lower bound of the true reach.
    """
    import pinocchio as pin

    model = load_robot(robot)
    data, frame = model.model.createData(), model.model.getFrameId(model.ee_frame)
    shoulder = reach_estimate(robot)[0]
    low, high = np.maximum(model.q_min, -np.pi), np.minimum(model.q_max, np.pi)
    best = 0.0
    for q in np.random.default_rng(0).uniform(low, high, (REACH_SAMPLES, model.nq)):
        pin.framesForwardKinematics(model.model, data, q)
        best = max(best, float(np.linalg.norm(data.oMf[frame].translation - shoulder)))
    return shoulder, best


#: Panda-sized clutter dimensions [m]: the remaining reach from the home tool position that :func:`arm_frame`
#: divides by (the clutter suite's unit)
REFERENCE_REMAINING_REACH_M = 0.747


@functools.cache
def arm_frame(robot: str | RobotFile) -> tuple[np.ndarray, np.ndarray, float]:
    """Home tool position ``p0`` (3,), horizontal heading ``h`` (3,) and length unit ``ell`` of an arm.

    ``h`` is the horizontal direction from the base axis to the tool at the home configuration; ``ell``
    blends 1 and the arm's remaining reach from there, ``D = reach - |p0 - shoulder|``
    (:func:`scenarios.reach.reach_estimate`), relative to the Panda's: ``ell = (1 + D / 0.747) / 2``
    (the clutter suite's unit; the traps use :func:`trap_frame`). Nothing in it names an arm.
    """
    p0 = _robot_geometry(robot)[0]
    shoulder, reach = reach_estimate(robot)
    h = np.array([p0[0], p0[1], 0.0])
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-6 else np.array([1.0, 0.0, 0.0])
    remaining = max(reach - float(np.linalg.norm(p0 - shoulder)), 0.0)
    return p0, h, 0.5 * (1.0 + remaining / REFERENCE_REMAINING_REACH_M)


def trap_frame(robot: str | RobotFile) -> tuple[np.ndarray, np.ndarray, float]:
    """Home tool position ``p0`` (3,), horizontal heading ``h`` (3,) and the traps' length unit ``ell``.

    ``p0`` and ``h`` as in :func:`arm_frame`; ``ell`` is the arm's reach from its shoulder
    (:func:`arm_reach`) relative to the Panda's, ``reach / 0.947 m``. Nothing in it names an arm.
    """
    p0, h, _ = arm_frame(robot)
    return p0, h, arm_reach(robot)[1] / REFERENCE_REACH_M


def _heading(p0, h, shoulder, reach, depth, height, share, turn) -> np.ndarray:
    """Horizontal unit direction ``u`` from ``p0`` toward a target ``share * reach`` from the shoulder.

    The target, ``height`` above ``p0``, lies on the circle about the base axis whose radius puts it at that
    distance from the shoulder, turned from ``h`` (to the side ``turn``, +1 or -1) by the angle that makes its
    horizontal distance from ``p0`` equal ``depth`` (straight along ``h`` when no angle does).
    """
    z = p0[2] + height - shoulder[2]
    radius = np.sqrt(max((share * reach) ** 2 - z**2, 1e-6))
    r0 = float(np.hypot(p0[0] - shoulder[0], p0[1] - shoulder[1]))
    cos = np.clip((r0**2 + radius**2 - depth**2) / (2.0 * r0 * radius), -1.0, 1.0)
    angle = turn * float(np.arccos(cos)) + float(np.arctan2(h[1], h[0]))
    target = shoulder[:2] + radius * np.array([np.cos(angle), np.sin(angle)])
    u = np.array([*(target - p0[:2]), 0.0])
    return u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-6 else h


def trap_geometry(seed: int, i: int, robot: str | RobotFile = "panda"):
    """Boxes ``[(center, half_extents, yaw), ...]``, the target, the kind and the closed side of trap ``i``.

    In the arm's frame of :func:`trap_frame` (``p0``, unit ``ell``): the trap's horizontal axis ``u`` points
    from ``p0`` to where the target goes, at ``(0.66..0.72)`` of the arm's reach from its shoulder
    (:func:`arm_reach`; ``u`` turns away from the home heading ``h``, to a side drawn per trap, as much as
    the arm's home pose asks, :func:`_heading`), side axis ``s = z x u``. The wall's centre sits
    ``(0.153..0.213) ell`` beyond ``p0`` along ``u``, ``(0.047..0.127) ell`` below it and ``+-0.04 ell``
    sideways; half width ``(0.15..0.17) ell``, half height ``(0.16..0.22) ell``, thickness 0.03 m; the target
    ``(0.15..0.18) ell`` behind the wall. The side wall runs from the wall's end back to ``0.107 ell`` behind
    ``p0`` (shorter, down to ``0.05 ell`` before ``p0``, when draws touch the arm's control spheres at the
    start). For the closed side, +1 = the ``+s`` side.
    """
    rng = np.random.default_rng([seed, i])
    p0, h, ell = trap_frame(robot)
    shoulder, reach = arm_reach(robot)
    up = np.array([0.0, 0.0, 1.0])
    kind = "symmetric" if i % 2 == 0 else "asymmetric"
    closed = (1 if (i // 2) % 2 else -1) if kind == "asymmetric" else 0
    for attempt in range(100):
        ahead, lateral, below = rng.uniform(0.153, 0.213), rng.uniform(-0.04, 0.04), rng.uniform(0.047, 0.127)
        hw, hz = rng.uniform(0.15, 0.17) * ell, rng.uniform(0.16, 0.22) * ell
        behind, shift, lift = rng.uniform(0.15, 0.18), rng.uniform(-0.03, 0.03), rng.uniform(-0.04, 0.04)
        share, turn = rng.uniform(*TARGET_REACH_SHARE), rng.choice([-1.0, 1.0])
        u = _heading(p0, h, shoulder, reach, (ahead + behind) * ell, (lift - below) * ell, share, turn)
        side, yaw = np.cross(up, u), float(np.arctan2(u[1], u[0]))
        wall = p0 + ell * (ahead * u + lateral * side - below * up)
        boxes = [(wall, np.array([0.015, hw, hz]), yaw)]
        target = wall + ell * (behind * u + shift * side + lift * up)
        if closed:
            # back to a little behind the home tool position; shorter after draws that touch the arm
            back = max(0.107 * (1.0 - attempt / 40.0), -0.05) * ell
            length = float((wall - p0) @ u) + back
            center = wall - 0.5 * length * u + closed * (hw - 0.015) * side
            boxes.append((center, np.array([0.5 * length, 0.015, hz]), yaw))
        boxes = [(np.round(c, 4), np.round(e, 4), round(y, 6)) for c, e, y in boxes]  # as written out
        primitives = [Box(c, e, rotation=rpy_matrix((0.0, 0.0, y))) for c, e, y in boxes]
        if start_clearance(robot, primitives) >= 0.02:
            return boxes, target, kind, closed
    raise RuntimeError(f"no trap geometry clear of {robot} for seed {seed}, scenario {i}")


@generator("traps")
def traps(n: int, seed: int = 0, robot: str | RobotFile = "panda") -> list[Scenario]:
    """Symmetric and asymmetric trap scenarios for ``robot`` (see the module docstring)."""
    out = []
    for i in range(n):
        boxes, target, kind, closed = trap_geometry(seed, i, robot)
        side = {0: "", 1: ", +s side closed", -1: ", -s side closed"}[closed]
        out.append(
            Scenario.model_validate(
                {
                    "name": f"trap-{slug(robot)}-{seed}-{i}",
                    "description": f"{kind} trap {i} of seed {seed} for {label(robot)}{side}",
                    "robot": robot,
                    "targets": [{"position": np.round(target, 4).tolist()}],
                    "obstacles": [
                        {
                            "type": "box",
                            "center": np.round(c, 4).tolist(),
                            "half_extents": np.round(e, 4).tolist(),
                            "rpy": [0.0, 0.0, round(y, 6)],
                        }
                        for c, e, y in boxes
                    ],
                    "duration_s": 5.0,
                    "seed": seed + i,
                    "tags": ["suite", "trap", kind],
                }
            )
        )
    return out


def pick_methods(spec: str | None, known=METHODS) -> tuple[list[str], str | None]:
    """The methods named in ``spec`` (comma-separated; ``None``: every one), in ``known``'s order.

    Returns:
        ``(methods, problem)``: ``problem`` names the unknown methods and the valid ones, else ``None``.

    """
    if spec is None:
        return list(known), None
    picked = [m.strip() for m in spec.split(",") if m.strip()]
    unknown = [m for m in picked if m not in known]
    if unknown or not picked:
        listed = ", ".join(unknown) or "(none given)"
        return [], f"--methods: unknown method(s) {listed}; valid: {', '.join(known)}"
    return [m for m in known if m in picked], None


def with_method(scenario: Scenario, method: str) -> Scenario:
    """``scenario`` set up for one of :data:`METHODS` (resolver, its parameters, the detour leaf)."""
    resolver, params, proposals = METHODS[method]
    leaves = {k: v for k, v in scenario.leaves.items() if k not in PROPOSALS}
    for name, overrides in (proposals or {}).items():
        leaves[name] = dict(overrides)
    return scenario.model_copy(
        update={"resolver": resolver, "resolver_params": dict(params), "leaves": leaves}
    )
