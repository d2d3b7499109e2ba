"""From a :class:`~scenarios.schema.Scenario` to what the runner needs: robot, flow, obstacles, motions.

The flow always has, in this order: ``target_rmp`` (the tool position), ``axis_target_rmp`` (only if a target
asks for an orientation), ``cspace_target_rmp`` (posture: the start configuration), ``joint_limit_rmp``,
``joint_velocity_cap_rmp``, ``damping_rmp``, ``collision_rmp`` (only with obstacles) and
``self_collision_rmp``; then ``detour_rmp`` (only with primitive obstacles, when the resolver is stochastic or
the scenario has a ``[leaves.detour_rmp]`` table) and ``body_detour_rmp`` (only with primitive obstacles and a
``[leaves.body_detour_rmp]`` table) and ``posture_rmp`` (likewise, with a ``[leaves.posture_rmp]`` table).
``[leaves.NAME]`` tables override their parameters.

The ``constrained`` resolver's bounds look ahead over the scenario's control period, and over the ticks a
command may be held when the faults drop ticks (:func:`constrained_defaults`); with sensor noise they keep
the joints three noise deviations inside their limits. ``resolver_params`` override both.

With ``[[cameras]]`` the collision leaf starts without obstacles: it gets the point cloud of each depth image
(:mod:`scenarios.cameras`), never the obstacles themselves.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

import numpy as np

import robots
from scenarios.errors import ScenarioError
from scenarios.models import Scenario, TargetSpec
from scenarios.obstacles import ObstacleMotion, build_obstacle, rpy_matrix
from scenarios.robot_source import load_robot

#: resolvers that make use of stochastic leaves: with them the flow gets the detour leaf
STOCHASTIC_RESOLVERS = ("wasserstein", "sampled")


@dataclass(frozen=True)
class Goal:
    """One target as the runner uses it: position [m] and the orientation asked, if any.

    ``rotation`` (3, 3) is a full world-from-tool orientation; ``axis`` (3,) a world direction for the tool's
    ``frame_axis`` column. At most one is set.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    axis: np.ndarray | None = None
    frame_axis: str = "z"
    hold_s: float = 0.0

    @property
    def has_orientation(self) -> bool:
        """Whether this goal asks for an orientation."""
        return self.rotation is not None or self.axis is not None

    @classmethod
    def of(cls, spec: TargetSpec) -> Goal:
        """Convert a target spec (``rpy`` to a rotation matrix, ``axis`` normalized)."""
        rotation = rpy_matrix(spec.rpy) if spec.rpy is not None else None
        axis = None
        if spec.axis is not None:
            axis = np.asarray(spec.axis, dtype=float)
            axis = axis / np.linalg.norm(axis)
        return cls(np.asarray(spec.position, dtype=float), rotation, axis, spec.frame_axis, spec.hold_s)

    def orientation_error(self, rotation: np.ndarray) -> float:
        """Angle [rad] between the tool orientation ``rotation`` (3, 3) and the one asked (0 if none)."""
        if self.rotation is not None:
            cos = 0.5 * (np.trace(self.rotation.T @ rotation) - 1.0)
            return _angle(cos)
        if self.axis is not None:
            column = rotation[:, "xyz".index(self.frame_axis)]
            return _angle(np.dot(column, self.axis))
        return 0.0


def _angle(cos: float) -> float:
    """``arccos`` [rad] of ``cos`` clipped to ``[-1, 1]`` (what ``np.clip`` gives, at a tenth of its cost)."""
    return float(np.arccos(min(max(cos, -1.0), 1.0)))


@dataclass
class Setup:
    """A scenario made runnable.

    Attributes:
        scenario: the scenario.
        robot: the loaded robot.
        flow: the RMP flow with its leaves.
        target_leaf: the ``target_rmp`` leaf (moved along the goal sequence).
        orientation_leaf: the ``axis_target_rmp`` leaf, or ``None``.
        collision_leaf: the ``collision_rmp`` leaf, or ``None`` without obstacles.
        goals: the targets, in order.
        obstacles: obstacle primitives at time zero.
        motions: index -> motion of every moving obstacle.
        q0: start configuration (nq,) [rad].
        resolver_name: the resolver in use.

    """

    scenario: Scenario
    robot: robots.Robot
    flow: object
    target_leaf: object
    orientation_leaf: object | None
    collision_leaf: object | None
    goals: list[Goal]
    obstacles: list
    motions: dict[int, ObstacleMotion] = field(default_factory=dict)
    q0: np.ndarray | None = None
    resolver_name: str = "deterministic"
    detour_leaf: object | None = None
    body_detour_leaf: object | None = None
    posture_leaf: object | None = None

    def set_goal(self, index: int) -> None:
        """Point the target leaves at goal ``index``; a goal without orientation keeps the previous one."""
        goal = self.goals[index]
        self.target_leaf.set_target(goal.position)
        for proposal in (self.detour_leaf, self.body_detour_leaf, self.posture_leaf):
            if proposal is not None:
                proposal.set_target(goal.position)
        if self.orientation_leaf is not None and goal.has_orientation:
            if goal.rotation is not None:
                self.orientation_leaf.set_target(rotation=goal.rotation)
            else:
                self.orientation_leaf.set_target(axis=goal.axis)


#: deceleration budget [m/s^2] of the constrained resolver's braking rows (:mod:`rmp.resolvers.braking`)
BRAKE_MPS2 = 10.0

#: a run of dropped ticks at least this likely is covered by the constrained resolver's look-ahead
HELD_TICKS_PROBABILITY = 1e-6


def constrained_defaults(scenario: Scenario) -> dict:
    """Defaults of the ``constrained`` resolver for ``scenario``: look-ahead, margins and braking budget.

    - ``dt = control_dt_s (1 + h)``: the bounds hold if the command is applied for ``1 + h`` periods, so a
      drive that holds the last command over ``h`` dropped ticks keeps the limits; ``h`` is the longest run
      of dropped ticks whose probability ``drop^h`` is at least :data:`HELD_TICKS_PROBABILITY` (0 without
      drops; 6 at ``drop = 0.1``).
    - ``margin = 3 noise_rad`` and ``velocity_margin = 3 noise_radps``: room for the noise of the measured
      positions and velocities.
    - ``brake_mps2 =`` :data:`BRAKE_MPS2`: every approaching obstacle clearance stays able to stop before
      contact at that deceleration, so an arm that comes in fast is not clipped into the obstacle by its
      acceleration limits.
    """
    faults = scenario.faults
    held = 0
    if faults.drop > 0.0:
        held = max(int(np.floor(np.log(HELD_TICKS_PROBABILITY) / np.log(faults.drop))), 0)
    dt = scenario.control_dt_s * (1 + held)
    return {
        "dt": dt,
        "margin": 3.0 * faults.noise_rad,
        "velocity_margin": 3.0 * faults.noise_radps,
        "brake_mps2": BRAKE_MPS2,
    }


def make_resolver(name: str, params: dict, seed: int | None):
    """Instantiate resolver ``name`` with ``params``; pass ``seed`` if the resolver takes one."""
    import rmp

    params = dict(params)
    cls = rmp.RESOLVERS.get(name)
    if seed is not None and cls is not None and "seed" in inspect.signature(cls).parameters:
        params.setdefault("seed", seed)
    return rmp.make_resolver(name, **params)


def _overrides(scenario: Scenario, name: str) -> dict:
    return dict(scenario.leaves.get(name, {}))


def _leaf(scenario: Scenario, name: str, factory, *args, **kwargs):
    """Create one leaf; an :class:`~rmp.errors.InvalidGain` becomes a :class:`ScenarioError` on its table."""
    from rmp.errors import InvalidGain

    try:
        return factory(*args, **kwargs, **_overrides(scenario, name))
    except InvalidGain as error:
        raise ScenarioError("", f"leaves.{name}", str(error)) from None


def _padded_limits(scenario: Scenario, robot) -> tuple:
    """``(q_min, q_max)`` shrunk by ``joint_limit_buffers`` (``(None, None)``: the model's own limits)."""
    buffers = scenario.joint_limit_buffers
    if buffers is None:
        return None, None
    if len(buffers) != robot.nq:
        raise ScenarioError(
            "", "joint_limit_buffers", f"expected {robot.nq} values, one per joint (got {len(buffers)})"
        )
    pad = np.asarray(buffers, dtype=float)
    return robot.model.lowerPositionLimit + pad, robot.model.upperPositionLimit - pad


def build_flow(scenario: Scenario, *, resolver: str | None = None, seed: int | None = None) -> Setup:
    """Build robot, resolver, flow and obstacles of ``scenario``.

    Args:
        scenario: a validated scenario.
        resolver: resolver name replacing the scenario's.
        seed: seed replacing the scenario's (passed to seeded resolvers).

    Raises:
        ScenarioError: a resolver parameter or leaf override is rejected (``file`` is empty: the caller
            knows it).

    """
    import rmp
    from rmp import leaves
    from rmp.errors import InvalidGain

    robot = load_robot(scenario.robot)
    resolver_name = resolver or scenario.resolver
    seed = scenario.seed if seed is None else seed
    params = dict(scenario.resolver_params)
    if resolver_name == "constrained":
        params = {**constrained_defaults(scenario), **params}
    try:
        solver = make_resolver(resolver_name, params, seed)
    except (InvalidGain, TypeError) as error:
        raise ScenarioError("", "resolver_params", str(error)) from None
    flow = rmp.Flow(robot, resolver=solver)
    goals = [Goal.of(t) for t in scenario.targets]
    q0 = robot.home.copy() if scenario.start == "home" else np.asarray(scenario.start, dtype=float)

    target_leaf = _leaf(scenario, "target_rmp", leaves.Target, robot.ee_frame, position=goals[0].position)
    flow.add(target_leaf)
    orientation_leaf = None
    if any(g.has_orientation for g in goals):
        first = goals[0]
        orientation_leaf = _leaf(
            scenario,
            "axis_target_rmp",
            leaves.OrientationTarget,
            robot.ee_frame,
            rotation=first.rotation,
            axis=first.axis,
            frame_axis=first.frame_axis,
        )
        flow.add(orientation_leaf)
    flow.add(_leaf(scenario, "cspace_target_rmp", leaves.CSpaceTarget, posture=q0))
    flow.add(_leaf(scenario, "joint_limit_rmp", leaves.JointLimits, *_padded_limits(scenario, robot)))
    flow.add(_leaf(scenario, "joint_velocity_cap_rmp", leaves.JointVelocityCap))
    flow.add(_leaf(scenario, "damping_rmp", leaves.Damping))
    obstacles = [build_obstacle(spec, scenario.source_dir or ".") for spec in scenario.obstacles]
    known = [] if scenario.cameras else obstacles  # with cameras the flow sees only their clouds
    collision_leaf = None
    if obstacles:
        collision_leaf = _leaf(scenario, "collision_rmp", leaves.CollisionAvoidance, known)
        flow.add(collision_leaf)
    flow.add(_leaf(scenario, "self_collision_rmp", leaves.SelfCollisionAvoidance))
    detour_leaf = None
    primitives = [ob for ob in known if isinstance(ob, rmp.Primitive)]
    if primitives and ("detour_rmp" in scenario.leaves or resolver_name in STOCHASTIC_RESOLVERS):
        detour_leaf = _leaf(
            scenario, "detour_rmp", leaves.Detour, robot.ee_frame, goals[0].position, primitives, seed=seed
        )
        flow.add(detour_leaf)
    body_detour_leaf = None
    if primitives and "body_detour_rmp" in scenario.leaves:  # what the flow knows, as for the tool's detour
        body_detour_leaf = _leaf(
            scenario, "body_detour_rmp", leaves.BodyDetour, goals[0].position, primitives, seed=seed + 1
        )
        flow.add(body_detour_leaf)
    posture_leaf = None
    if primitives and "posture_rmp" in scenario.leaves:
        posture_leaf = _leaf(
            scenario, "posture_rmp", leaves.PostureProposal, goals[0].position, primitives, seed=seed + 2
        )
        flow.add(posture_leaf)
    motions = {i: ObstacleMotion.of(spec) for i, spec in enumerate(scenario.obstacles) if spec.motion}
    return Setup(
        scenario=scenario,
        robot=robot,
        flow=flow,
        target_leaf=target_leaf,
        orientation_leaf=orientation_leaf,
        collision_leaf=collision_leaf,
        detour_leaf=detour_leaf,
        body_detour_leaf=body_detour_leaf,
        posture_leaf=posture_leaf,
        goals=goals,
        obstacles=obstacles,
        motions=motions,
        q0=q0,
        resolver_name=resolver_name,
    )


def core_available() -> bool:
    """Whether the RMP core (``rmp.Flow`` and the leaves) is importable."""
    try:
        import rmp
        from rmp import leaves

        return hasattr(rmp, "Flow") and hasattr(leaves, "Target")
    except ImportError:
        return False
