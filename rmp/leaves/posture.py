"""Posture proposal leaf (``posture_rmp``): when the arm's body is stuck on an obstacle, other arm postures.

The tool's and the body's detours (:class:`~rmp.leaves.Detour`, :class:`~rmp.leaves.BodyDetour`) propose
ways around in task space; an arm whose forearm rests on a wall's end may need a posture change instead (the
elbow or the wrist on the other side) that no task-space way proposes. This leaf proposes such postures in
joint space: collision-free IK solutions for the target (:mod:`rmp.leaves.postures`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.distributions import Samples
from rmp.errors import InvalidGain, ShapeError
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.geometry.primitives import Primitive
from rmp.kinematics import Kinematics
from rmp.leaves.base import Leaf, LeafTerms
from rmp.leaves.postures import (
    PostureModel,
    clearances,
    distinct,
    nearest_turns,
    path_clearance,
    solve_ik,
    spring_path,
    via_point,
)
from rmp.maps.joints import JointSpace


class PostureProposal(Leaf):
    r"""A proposal of joint accelerations toward collision-free postures that reach the target.

    Task map: ``x = q`` (nv,), ``J = I``, ``Jdot q_dot = 0`` (:class:`rmp.maps.JointSpace`).

    *Postures*: once per target and obstacle set (when first needed), position IK for the target with a
    clearance push in the tool's null space (:func:`rmp.leaves.postures.solve_ik`, ``margin = ik_margin`` [m],
    ``ik_clear_iterations`` steps: a start whose IK ends with the arm among the obstacles, as from a
    configuration stuck at them, needs more than 40 to come clear) from ``n_starts`` starts (the present
    configuration, the robot's home, seeded draws about the present configuration with deviation
    ``start_spread`` [rad], seeded uniform draws within the joint limits); the solutions within
    ``ik_tolerance`` [m] of the target, each revolute joint turned by whole turns to lie nearest the present
    configuration (:func:`~rmp.leaves.postures.nearest_turns`: the same placements; a joint that turns +-2 pi,
    as on the UR5 and the xArm7, can otherwise land a turn away), whose control spheres clear every obstacle
    by ``posture_clearance`` [m] (by ``min_clearance`` [m] when none does: a target among close obstacles, as
    in a bin or a shelf) are clustered (:func:`~rmp.leaves.postures.distinct`, ``separation`` [rad], at most
    ``max_postures``, nearest to the present configuration first) into the postures ``q*_m`` (labels ``m = 0,
    1, ...``). The solve runs inside the control step where it is first needed: 7-7.5 ms for 32 starts on the
    registered arms on a loaded machine (2.5-3 ms with 40 push steps; compiled, and the compiled code is
    loaded when the leaf is bound), once per target, not per step.

    *Stuck*: the tool has come no closer to the target than ``stuck_progress`` [m] over ``stuck_steps``
    control steps, is farther than ``reach_distance`` [m] from it, and a control sphere's surface is within
    ``engage_distance`` [m] of an obstacle. Then an *episode* starts: a posture is *open* when the straight
    joint-space segment from ``q`` to it keeps every control sphere at least ``path_clearance`` [m] from the
    obstacles (:func:`~rmp.leaves.postures.path_clearance`; negative: an overlap of the straight segment
    that the collision leaf bends around is tolerated). When the straight segment comes closer to the
    obstacles than ``c = min(via_clearance, c(q), c(q*))`` [m] (``c(.)`` the clearance of a configuration:
    closer than its ends and ``via_clearance``), a *via point* ``q_v`` is sought
    (:func:`~rmp.leaves.postures.via_point`: ``via_points`` seeded draws about the segment with deviation
    ``via_spread`` [rad], the shortest path ``q -> q_v -> q*`` whose two segments clear ``c``); if one is
    found the posture is open through it. The nearest open posture not tried yet in the episode (by the
    length of its path) is *chosen*. When that length has not shrunk by ``progress`` [rad] over
    ``retry_steps`` steps, the chosen posture counts as tried and the next one is chosen. The episode ends
    (the leaf is off and watches for being stuck again) when the tool is within ``release_distance`` [m] of
    the target, ``q`` within ``release_posture`` [rad] of the chosen posture, or no posture is left to
    choose. Outside episodes the policy returns ``None``: the flow is exactly the flow without the leaf.

    *Settled*: within ``settle_distance`` [rad] of the chosen posture (its via point behind), when the path
    that the pull below takes from ``(q, q_dot)`` to it (:func:`~rmp.leaves.postures.spring_path`: the
    joint spring-damper with gains ``k_p``, ``k_d``, from the present velocity) keeps every control sphere
    at least ``settle_clearance`` [m] from the obstacles (checked each step until it does; exact while
    ``settle_distance <= r``, where the pull is linear), the leaf settles: its metric becomes
    ``settle_metric_scalar``, large enough to override the collision leaf's barrier (which, at a goal among
    close obstacles as in a shelf, balances the target's pull 1-2 cm short of it), and the episode holds
    the posture instead of releasing it. The path is checked against the
    obstacles as they are: when they change at all (a moving obstacle, a new cloud) the leaf leaves the
    settled state and checks the path again at its next step; when the target moves, the episode ends.

    In an episode, with ``e_m = q*_m - q`` (``e_m = q_v - q`` while posture ``m`` has a via point farther
    than ``via_release`` [rad]; within it the via point is dropped):

    - accelerations: ``K = n_samples`` samples ``y_k = k_p e_m / max(1, |e_m| / r) - k_d q_dot + s eps_k``
      (``k_p = position_gain`` [1/s^2], ``k_d = damping_gain`` [1/s], ``r = robust_position_term_thresh``
      [rad], ``s = sample_std`` [rad/s^2], ``eps_k ~ N(0, I)`` seeded by ``seed``), all toward the chosen
      posture (``commit = 1``) or split evenly between the open postures not tried (``commit = 0``);
      ``Samples.labels`` = the posture;
    - metric ``M = mu I`` (``mu = metric_scalar``), ten times the pulled-back metric of the target leaf far
      from its goal, so that the posture change wins over the target's straight pull and the detours' ways
      (with a metric of their size, ``10^4 I``, the arm stalled half way, the pulls in balance) while the
      collision leaf's barrier still rules near the obstacles; settled, ``mu = settle_metric_scalar`` and
      every sample pulls toward the chosen posture.
    """

    name = "posture_rmp"
    vectorized = False
    defaults = {
        "position_gain": 30.0,
        "damping_gain": 10.0,
        "robust_position_term_thresh": 1.0,
        "metric_scalar": 100000.0,
        "sample_std": 1.0,
        "n_samples": 32,
        "n_starts": 32,
        "ik_tolerance": 0.005,
        "posture_clearance": 0.015,
        "min_clearance": 0.005,
        "ik_margin": 0.06,
        "ik_clear_iterations": 150,
        "start_spread": 0.7,
        "separation": 0.8,
        "max_postures": 4,
        "engage_distance": 0.04,
        "reach_distance": 0.01,
        "stuck_progress": 0.01,
        "stuck_steps": 300,
        "retry_steps": 300,
        "progress": 0.02,
        "release_distance": 0.01,
        "release_posture": 0.1,
        "path_clearance": -0.05,
        "via_points": 256,
        "via_spread": 0.8,
        "via_clearance": 0.05,
        "via_release": 0.2,
        "commit": 1,
        "settle_distance": 0.3,
        "settle_clearance": 0.003,
        "settle_metric_scalar": 1e8,
    }

    def __init__(
        self, target, obstacles: Sequence[Primitive] = (), seed: int = 0, weight: float = 1.0, **params
    ):
        super().__init__(JointSpace(), weight, **params)
        if self.position_gain <= 0.0 or self.damping_gain <= 0.0:
            raise InvalidGain(f"{self.name}: position_gain and damping_gain must be > 0 (a damped spring)")
        if self.settle_distance < 0.0 or self.settle_metric_scalar <= 0.0:
            raise InvalidGain(
                f"{self.name}: settle_distance must be >= 0 (0: never settles) and settle_metric_scalar > 0"
            )
        for key in ("n_samples", "n_starts", "max_postures", "stuck_steps"):
            if int(self.params[key]) < 1 or (key == "n_samples" and int(self.n_samples) < 2):
                raise InvalidGain(f"{self.name}: {key} must be >= {2 if key == 'n_samples' else 1}")
        self.seed = int(seed)
        self.rng = np.random.default_rng(seed)
        if int(self.via_points) < 0:
            raise InvalidGain(f"{self.name}: via_points must be >= 0 (0: no via points)")
        if int(self.ik_clear_iterations) < 0:
            raise InvalidGain(f"{self.name}: ik_clear_iterations must be >= 0 (0: no clearance push)")
        self._via_rng = np.random.default_rng([self.seed, 1])  # its own stream: the samples' stay the same
        self._vias: dict[int, np.ndarray] = {}
        self.settled = False
        self.set_target(target)
        self.update(obstacles)
        self.postures = np.zeros((0, 0))
        self.open_postures: tuple[int, ...] = ()
        self.active = False
        self._count = 0
        self._open: tuple[int, ...] = ()
        self._tried: set[int] = set()
        self._closest = np.inf
        self.chosen: int | None = None

    def bind(self, robot, kinematics) -> None:
        """Take the tool frame, joint limits and control spheres of ``robot``; bind the joint-space map."""
        super().bind(robot, kinematics)
        self._model = PostureModel(robot)
        self._model.load_kernels()
        self._home = np.asarray(robot.home, dtype=float)
        spheres = robot.spheres
        self._joints, self._offsets = kinematics.attach(spheres.frame_ids, spheres.centers)
        self._tool = kinematics.attach(np.array([kinematics.frame_id(robot.ee_frame)]), np.zeros((1, 3)))
        self.postures = np.zeros((0, kinematics.model.nq))

    def set_target(self, position) -> None:
        """Move the target (3,) [m]; the postures are solved again when next needed."""
        position = np.asarray(position, dtype=float)
        if position.shape != (3,):
            raise ShapeError("PostureProposal.target", (3,), position.shape)
        if getattr(self, "target", None) is None or not np.array_equal(position, self.target):
            self.target = position
            self._stale = True
            self._closest, self._count, self.active, self.chosen = np.inf, 0, False, None
            self.settled = False

    def update(self, obstacles: Sequence[Primitive]) -> None:
        """Replace the obstacles; the postures are solved again when next needed if they moved (> 1 cm)."""
        new = ObstacleSet(obstacles)
        old = getattr(self, "obstacles", None)
        same = (
            old is not None
            and len(old) == len(new)
            and np.array_equal(old.kinds, new.kinds)
            and np.allclose(old.params, new.params, atol=0.01, rtol=0.0)
        )
        if not same:
            self.obstacles = new
            self._stale = True
        if self.settled and not (same and np.array_equal(old.params, new.params)):
            self.settled = False  # the settled pull was checked against the obstacles as they were

    def solve(self, q: np.ndarray) -> np.ndarray:
        """Solve the postures for the present target and obstacles from ``q`` (class docstring); (M, nq)."""
        pm = self._model
        rng = np.random.default_rng(self.seed)
        count = int(self.n_starts)
        near = q + self.start_spread * rng.standard_normal(((count - 2) // 2, len(q)))
        far = rng.uniform(
            np.maximum(pm.low, -np.pi), np.minimum(pm.high, np.pi), (count - 2 - len(near), len(q))
        )
        starts = np.clip(np.vstack([q, self._home, near, far]), pm.low, pm.high)[:count]
        push = int(self.ik_clear_iterations)
        Q, errors = solve_ik(pm, self.target, starts, self.obstacles, self.ik_margin, clear_iterations=push)
        good = errors < self.ik_tolerance
        Q = nearest_turns(pm, Q[good], q)
        if len(Q):
            clear = clearances(pm, Q, self.obstacles)
            floor = self.posture_clearance if (clear >= self.posture_clearance).any() else self.min_clearance
            Q = Q[clear >= floor]
        self.postures = Q[distinct(Q, q, self.separation, int(self.max_postures))] if len(Q) else Q
        self._stale = False
        return self.postures

    def evaluate(self, kinematics: Kinematics) -> LeafTerms:
        """The joint-space task and the policy, with the tool and sphere positions from ``kinematics``."""
        task = self._task(kinematics)
        tool = kinematics.positions(*self._tool)[0]
        out = self._policy(
            task.x[0], task.xd[0], lambda: kinematics.positions(self._joints, self._offsets), tool
        )
        terms = self._inactive(task) if out is None else self._stochastic(task, out, 1, task.x.shape[1])
        self._last, self._last_stamp = terms, kinematics.stamp
        return terms

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Samples toward the open postures (nv,), or ``None`` when not stuck (class docstring)."""
        pm = self._model
        return self._policy(x, xd, lambda: pm.sphere_centres(x), pm.tool(x))

    def _policy(self, q, qd, points, tool):
        """The policy at ``(q, qd)``; ``points()`` gives the control spheres' centres, ``tool`` the tool."""
        self.open_postures = ()
        if len(self.obstacles) == 0:
            self.active, self._count = False, 0
            return None
        far = float(np.linalg.norm(tool - self.target))
        if self.active and not self.settled:
            self._settle(q, qd)
        if self.settled:
            pass  # holding the chosen posture (class docstring: settled)
        elif self.active:
            gap = np.inf if self.chosen is None else float(np.linalg.norm(self.postures[self.chosen] - q))
            if far < self.release_distance or gap < self.release_posture:
                self.active, self._count, self.chosen, self._closest = False, 0, None, far
                return None
            gap = self._remaining(self.chosen, q)
            if gap < self._best - self.progress:
                self._best, self._count = gap, 0
            else:
                self._count += 1
            if self._count >= self.retry_steps and self.chosen is not None:  # no progress: the next posture
                self._tried.add(self.chosen)
                self._choose(q)
        else:
            if far < self._closest - self.stuck_progress:  # progress toward the target
                self._closest, self._count = far, 0
                return None
            self._count += 1
            if self._count < self.stuck_steps or far < self.reach_distance:
                return None
            near = float((self.obstacles.distances(points()).min(axis=1) - self._model.radii).min())
            if near >= self.engage_distance:
                return None
            self.active, self._tried = True, set()
            if self._stale:
                self.solve(q)
            self._choose(q)
        if self.chosen is None:  # nothing open from here: off, and stuck again later from elsewhere
            self.active, self._count, self._closest = False, 0, far
            return None
        ways = np.array(self._open) if not (self.commit or self.settled) else np.array([self.chosen])
        self.open_postures = tuple(int(w) for w in ways)
        K = int(self.n_samples)
        labels = ways[np.arange(K) % len(ways)]
        goals = {int(m): self._goal(int(m), q) for m in ways}
        e = np.array([goals[int(m)] for m in labels]) - q  # (K, nv)
        gain = self.position_gain / np.maximum(
            1.0, np.linalg.norm(e, axis=1) / self.robust_position_term_thresh
        )
        y = gain[:, None] * e - self.damping_gain * qd + self.sample_std * self.rng.standard_normal(e.shape)
        mu = self.settle_metric_scalar if self.settled else self.metric_scalar
        return Samples(y, labels), mu * np.eye(len(q))

    def _settle(self, q, qd) -> None:
        """Settle on the chosen posture when near it and the pull's path clears the obstacles (docstring)."""
        m = self.chosen
        if m is None or m in self._vias or np.linalg.norm(self.postures[m] - q) > self.settle_distance:
            return
        path = spring_path(q, qd, self.postures[m], self.position_gain, self.damping_gain)
        if clearances(self._model, path, self.obstacles).min() >= self.settle_clearance:
            self.settled = True

    def _choose(self, q) -> None:
        """The open postures not tried in this episode and the nearest of them (``None``: none is left)."""
        self._count = 0
        self._best = np.inf
        self._check_open(q)
        if not self._open:
            self.chosen = None
            return
        distances = [self._remaining(m, q) for m in self._open]
        self.chosen = self._open[int(np.argmin(distances))]
        self._best = float(min(distances))

    def _check_open(self, q) -> None:
        """Which postures not tried are open from ``q``, and their via points (class docstring)."""
        pm, opened, self._vias = self._model, [], {}
        ends = clearances(pm, np.vstack([q[None], self.postures]), self.obstacles)
        for m in range(len(self.postures)):
            if m in self._tried:
                continue
            direct = path_clearance(pm, q, self.postures[m], self.obstacles)
            needed = min(self.via_clearance, ends[0], ends[m + 1])
            if direct < needed and self.via_points > 0:
                via, clear = via_point(
                    pm, q, self.postures[m], self.obstacles, self._via_rng, int(self.via_points),
                    self.via_spread, needed,
                )  # fmt: skip
                if clear >= needed:
                    self._vias[m] = via
                    opened.append(m)
                    continue
            if direct >= self.path_clearance:
                opened.append(m)
        self._open = tuple(opened)

    def _goal(self, m: int, q) -> np.ndarray:
        """Where the pull toward posture ``m`` points: its via point until within ``via_release``, then it."""
        via = self._vias.get(m)
        if via is not None and np.linalg.norm(via - q) < self.via_release:
            del self._vias[m]
            via = None
        return self.postures[m] if via is None else via

    def _remaining(self, m: int, q) -> float:
        """The joint-space length [rad] of posture ``m``'s path from ``q``: through its via point if any."""
        via = self._vias.get(m)
        if via is None:
            return float(np.linalg.norm(self.postures[m] - q))
        return float(np.linalg.norm(via - q) + np.linalg.norm(self.postures[m] - via))
