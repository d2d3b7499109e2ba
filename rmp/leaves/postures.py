"""Collision-free arm postures that put the tool at a target: seeded IK, clearance checks, clustering.

What :class:`~rmp.leaves.PostureProposal` proposes, from what a flow is given (the target, the obstacles of
the collision leaf, the robot model and its control spheres):

- :func:`solve_ik`: damped least squares on the tool position, ``dq = J^T (J J^T + lambda^2 I)^-1 (x* - x)``
  (``J`` the tool's linear Jacobian), clipped to the joint limits, from several seeded starts;
- :func:`clearances`: the smallest clearance ``min_so phi_o(c_s(q)) - r_s`` [m] of the control spheres of
  configurations ``q`` to the obstacles;
- :func:`nearest_turns`: each solution's revolute joints turned by whole turns (the same placements) to
  lie nearest a reference configuration, within the limits;
- :func:`distinct`: a greedy clustering, nearest to a reference configuration first, that keeps solutions
  at least a joint distance apart (one representative per posture);
- :func:`path_clearance`: the smallest clearance along the straight joint-space segment between two
  configurations, measured every :data:`PATH_STEP` radians;
- :func:`via_point`: a configuration through which two straight segments join two configurations clear of
  the obstacles, found among seeded draws;
- :func:`spring_path`: the configurations a joint-space spring-damper passes through from a configuration
  and velocity to its rest point (the path of a settling pull, whose clearances :func:`clearances` checks).

On chains of 1-DoF joints (every registered arm) :func:`solve_ik` and :func:`clearances` run compiled
(:mod:`rmp.leaves.posture_kernels`): the same iterations as the Pinocchio loops kept here for other models,
to round-off.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rmp.geometry import distance
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.kinematics import Kinematics
from rmp.leaves import posture_kernels


class PostureModel:
    """A robot's tool frame, joint limits and control spheres, with a Pinocchio data of its own.

    Args:
        robot: a :class:`robots.Robot` (its ``model``, ``ee_frame``, ``q_min``, ``q_max``, ``spheres``).
        limit_margin: distance [rad] kept from every joint limit by the solutions.

    """

    def __init__(self, robot, limit_margin: float = 0.05):
        self.model = robot.model
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(robot.ee_frame)
        low, high = np.asarray(robot.q_min, dtype=float), np.asarray(robot.q_max, dtype=float)
        # continuous joints (infinite limits): one turn either way
        self.low = np.maximum(low, -2.0 * np.pi) + limit_margin
        self.high = np.minimum(high, 2.0 * np.pi) - limit_margin
        #: configuration indices of the 1-DoF revolute joints (``q_j``, ``q_j + 2 pi``: the same placements)
        self.revolute = _revolute_indices(self.model)
        spheres = robot.spheres
        self.sphere_frames = np.asarray(spheres.frame_ids, dtype=int)
        self.sphere_centers = np.asarray(spheres.centers, dtype=float)
        self.radii = np.asarray(spheres.radii, dtype=float)
        self.frames = np.unique(self.sphere_frames)
        self._slot = np.searchsorted(self.frames, self.sphere_frames)
        kinematics = Kinematics(self.model)
        #: the compiled chain pass's arguments (``None``: the Pinocchio loops run)
        self.chain = kinematics.chain
        self.supports = kinematics.supports
        (self.tool_joint,), (self.tool_offset,) = kinematics.attach(np.array([self.frame]), np.zeros((1, 3)))
        self.sphere_joints, self.sphere_offsets = kinematics.attach(self.sphere_frames, self.sphere_centers)

    def load_kernels(self) -> None:
        """Load (or, on first use after an install or edit, compile) the compiled IK and clearances.

        A call with no configurations, so that the first solve inside a control loop does not pay for it.
        """
        if self.chain is not None:
            none, kinds, params = np.zeros((0, self.model.nq)), *_NO_OBSTACLES
            posture_kernels.solve_positions(
                none, np.zeros(3), *self.chain, self.supports, self.tool_joint, self.tool_offset,
                self.sphere_joints, self.sphere_offsets, self.radii, kinds, params, self.low, self.high,
                0.0, 1, 1, 1.0, 1.0,
            )  # fmt: skip
            posture_kernels.configuration_clearances(
                none, *self.chain, self.sphere_joints, self.sphere_offsets, self.radii, kinds, params
            )

    def tool(self, q: np.ndarray) -> np.ndarray:
        """The tool position (3,) [m] at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame].translation.copy()

    def sphere_centres(self, q: np.ndarray) -> np.ndarray:
        """World centres (S, 3) [m] of the control spheres at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return _centres(self)


def solve_ik(
    pm: PostureModel,
    target: np.ndarray,
    starts: np.ndarray,
    obstacles: ObstacleSet | None = None,
    margin: float = 0.0,
    iterations: int = 60,
    clear_iterations: int = 40,
    clear_gain: float = 4.0,
    damping: float = 0.05,
) -> tuple[np.ndarray, np.ndarray]:
    """Position IK of the tool for ``target`` (3,) [m] from each row of ``starts`` (N, nq), off obstacles.

    First damped least squares on the tool, ``dq = J^T (J J^T + lambda^2 I)^-1 e`` (``e = x* - x``,
    ``lambda = damping`` [m]), until ``|e| < 1e-4`` m; then, for the starts within 1 cm,
    ``clear_iterations`` steps that hold the tool and move in its null space to raise the clearances below
    ``margin`` [m]: ``dq = J^+ e + (I - J^+ J) g``, ``J^+ = J^T (J J^T + lambda^2 I)^-1``,
    ``g = k_c sum_s (margin - d_s)^+ J_s^T n_s`` (``d_s = phi_o(c_s) - r_s`` the clearance of sphere ``s``
    to its nearest obstacle ``o``, ``n_s`` its outward normal, ``J_s`` the centre's Jacobian,
    ``k_c = clear_gain``). Every step's norm is capped at 0.5 rad and the configuration clipped to the
    limits.

    Returns:
        ``(solutions (N, nq), errors (N,) [m])``: the last iterate of each start and its tool error.

    """
    avoid = obstacles is not None and len(obstacles) > 0 and clear_iterations > 0
    if pm.chain is not None:
        kinds, params = (obstacles.kinds, obstacles.params) if avoid else _NO_OBSTACLES
        return posture_kernels.solve_positions(
            np.array(starts, dtype=float), np.asarray(target, dtype=float), *pm.chain, pm.supports,
            pm.tool_joint, pm.tool_offset, pm.sphere_joints, pm.sphere_offsets, pm.radii, kinds, params,
            pm.low, pm.high, margin, iterations, clear_iterations, clear_gain, damping,
        )  # fmt: skip
    model, data, frame = pm.model, pm.data, pm.frame
    out, errors = np.array(starts, dtype=float), np.empty(len(starts))
    lam2 = damping**2 * np.eye(3)
    for n, q in enumerate(out):
        for _ in range(iterations):
            pin.framesForwardKinematics(model, data, q)
            e = target - data.oMf[frame].translation
            if e @ e < 1e-8:
                break
            J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            q[:] = np.clip(q + _capped(J.T @ np.linalg.solve(J @ J.T + lam2, e)), pm.low, pm.high)
        if avoid and np.linalg.norm(target - pm.tool(q)) < 0.01:
            for _ in range(clear_iterations):
                pin.computeJointJacobians(model, data, q)
                pin.updateFramePlacements(model, data)
                e = target - data.oMf[frame].translation
                J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
                pinv = J.T @ np.linalg.inv(J @ J.T + lam2)
                g = _clearance_gradient(pm, obstacles, margin)
                if g is None:
                    break
                g *= clear_gain
                dq = pinv @ e + g - pinv @ (J @ g)
                q[:] = np.clip(q + _capped(dq), pm.low, pm.high)
        errors[n] = np.linalg.norm(target - pm.tool(q))
    return out, errors


_NO_OBSTACLES = distance.pack([])


def _revolute_indices(model: pin.Model) -> np.ndarray:
    """Configuration indices of ``model``'s 1-DoF joints whose motion subspace is a pure rotation."""
    found = []
    for joint in model.joints[1:]:
        if joint.nq != 1 or joint.nv != 1:
            continue
        joint_data = joint.createData()
        joint.calc(joint_data, np.zeros(model.nq))
        S = np.asarray(joint_data.S, dtype=float).reshape(6)
        if np.allclose(S[:3], 0.0):
            found.append(joint.idx_q)
    return np.array(found, dtype=int)


def nearest_turns(pm: PostureModel, Q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``Q`` (N, nq) with each revolute joint turned by ``2 pi k`` to lie nearest ``reference`` (nq,).

    A revolute joint at ``q_j`` and at ``q_j + 2 pi k`` puts every link at the same placement, so the tool
    error and the clearances stay the same; of the turns ``k`` that keep ``q_j`` within the limits
    (``pm.low``, ``pm.high``), the one nearest ``reference_j`` is taken (``k = 0`` when none is nearer).
    On an arm whose joints turn +-2 pi (the UR5's, the xArm7's) a solution from a far start can be a whole
    turn away from the same posture near ``reference``.
    """
    out = np.array(Q, dtype=float)
    for j in pm.revolute:
        turns = out[:, j, None] + 2.0 * np.pi * np.arange(-2, 3)[None, :]  # (N, 5): k = -2 .. 2
        gap = np.abs(turns - reference[j])
        gap[(turns < pm.low[j]) | (turns > pm.high[j])] = np.inf
        gap[:, 2] = np.abs(out[:, j] - reference[j])  # k = 0 (no turn) is always allowed
        out[:, j] = turns[np.arange(len(out)), np.argmin(gap, axis=1)]
    return out


def _capped(dq: np.ndarray, largest: float = 0.5) -> np.ndarray:
    norm = float(np.linalg.norm(dq))
    return dq * (largest / norm) if norm > largest else dq


def _clearance_gradient(pm: PostureModel, obstacles: ObstacleSet, margin: float) -> np.ndarray | None:
    """``g = sum_s (margin - d_s)^+ J_s^T n_s`` (nv,) at the state in ``pm.data``, ``None`` if all clear."""
    centres = _centres(pm)
    D = obstacles.distances(centres) - pm.radii[:, None]
    nearest = np.argmin(D, axis=1)
    d = D[np.arange(len(D)), nearest]
    low = np.flatnonzero(d < margin)
    if not len(low):
        return None
    normals = obstacles.terms(centres[low], nearest[low], np.zeros((len(low), 3)))[0]
    frames = pm.sphere_frames[low]
    Jf = np.array([pin.getFrameJacobian(pm.model, pm.data, int(f), pin.LOCAL_WORLD_ALIGNED) for f in frames])
    origins = np.array([pm.data.oMf[int(f)].translation for f in frames])
    # v_p = v_o + w x (p - o): n . v_p = n . v_o + ((p - o) x n) . w
    lever = np.cross(centres[low] - origins, normals)
    rows = np.einsum("li,lin->ln", normals, Jf[:, :3]) + np.einsum("li,lin->ln", lever, Jf[:, 3:])
    return (margin - d[low]) @ rows


def _centres(pm: PostureModel) -> np.ndarray:
    """Control-sphere centres (S, 3) [m] from the frame placements already in ``pm.data``."""
    R = np.array([pm.data.oMf[int(f)].rotation for f in pm.frames])[pm._slot]
    t = np.array([pm.data.oMf[int(f)].translation for f in pm.frames])[pm._slot]
    return np.einsum("sij,sj->si", R, pm.sphere_centers) + t


def clearances(pm: PostureModel, Q: np.ndarray, obstacles: ObstacleSet) -> np.ndarray:
    """The smallest control-sphere clearance (N,) [m] of each configuration ``Q`` (N, nq) to ``obstacles``."""
    if len(obstacles) == 0:
        return np.full(len(Q), np.inf)
    if pm.chain is not None:
        return posture_kernels.configuration_clearances(
            np.ascontiguousarray(Q, dtype=float), *pm.chain, pm.sphere_joints, pm.sphere_offsets, pm.radii,
            obstacles.kinds, obstacles.params,
        )  # fmt: skip
    return np.array(
        [float((obstacles.distances(pm.sphere_centres(q)).min(axis=1) - pm.radii).min()) for q in Q]
    )


#: the largest joint-space step [rad] between the configurations a path's check measures
PATH_STEP = 0.05


def path_clearance(
    pm: PostureModel, q0: np.ndarray, q1: np.ndarray, obstacles: ObstacleSet, points: int | None = None
) -> float:
    """The smallest clearance [m] at configurations evenly spaced on ``(q0, q1]`` (joint space).

    ``points`` of them; by default ``max(8, ceil(|q1 - q0| / PATH_STEP))``.
    """
    if points is None:
        points = _points(float(np.linalg.norm(q1 - q0)))
    s = np.arange(1, points + 1)[:, None] / points
    return float(clearances(pm, q0 + s * (q1 - q0), obstacles).min())


def via_point(
    pm: PostureModel,
    q0: np.ndarray,
    q1: np.ndarray,
    obstacles: ObstacleSet,
    rng: np.random.Generator,
    count: int = 256,
    spread: float = 0.8,
    needed: float = 0.0,
) -> tuple[np.ndarray, float]:
    """A via configuration ``q_v`` for the joint path ``q0 -> q_v -> q1`` and that path's clearance [m].

    Draws ``count`` candidates ``q_v = q0 + t (q1 - q0) + spread eps`` (``t ~ U(0.2, 0.8)``,
    ``eps ~ N(0, I)``, ``spread`` [rad]; clipped to the limits). A path's clearance is the smallest over
    its two segments: first measured at 8 configurations per segment (which overestimates it: a sphere
    can pass an obstacle between two of them), then, for those that clear ``needed`` [m] there, shortest
    path ``|q_v - q0| + |q1 - q_v|`` first and 16 at a time, at :data:`PATH_STEP` as
    :func:`path_clearance` does. Returns the shortest that clears ``needed`` at that resolution; when none
    does, the one of the largest clearance (measured finely if any was).
    """
    n = len(q0)
    t = rng.uniform(0.2, 0.8, (count, 1))
    V = np.clip(q0 + t * (q1 - q0) + spread * rng.standard_normal((count, n)), pm.low, pm.high)
    coarse = _legs_clearance(pm, q0, q1, V, obstacles, 8)
    length = np.linalg.norm(V - q0, axis=1) + np.linalg.norm(q1 - V, axis=1)
    order = np.flatnonzero(coarse >= needed)
    order = order[np.argsort(length[order], kind="stable")]
    best, best_clear = int(np.argmax(coarse)), float(coarse.max())
    checked = False
    for chunk in np.array_split(order, max(1, -(-len(order) // 16))) if len(order) else ():
        legs = np.maximum(np.linalg.norm(V[chunk] - q0, axis=1), np.linalg.norm(q1 - V[chunk], axis=1))
        fine = _legs_clearance(pm, q0, q1, V[chunk], obstacles, _points(float(legs.max())))
        good = np.flatnonzero(fine >= needed)
        if len(good):  # the chunk is in order of length: its first good one is the shortest
            return V[chunk[good[0]]], float(fine[good[0]])
        if not checked or fine.max() > best_clear:
            best, best_clear, checked = int(chunk[np.argmax(fine)]), float(fine.max()), True
    return V[best], best_clear


def spring_path(
    q0: np.ndarray, v0: np.ndarray, q1: np.ndarray, k_p: float, k_d: float, decay: float = 1e-3
) -> np.ndarray:
    r"""Configurations (N, nq) of ``q_ddot = k_p (q1 - q) - k_d q_dot`` from ``(q0, v0)``, toward ``q1``.

    With ``e = q - q1`` the motion is ``e(t) = f(t) e_0 + g(t) v_0``: for the roots ``l_1, l_2`` of
    ``s^2 + k_d s + k_p``, ``f = (l_1 e^{l_2 t} - l_2 e^{l_1 t}) / (l_1 - l_2)`` and
    ``g = (e^{l_1 t} - e^{l_2 t}) / (l_1 - l_2)`` (real parts when the roots are complex; a double root
    ``l``: ``f = (1 - l t) e^{l t}``, ``g = t e^{l t}``). Sampled at ``N`` times evenly spaced on ``(0, T]``,
    ``T`` the time in which the slower mode decays to ``decay`` (``e^{Re(l) T} = decay``), with ``N`` such
    that consecutive configurations are at most :data:`PATH_STEP` apart (at least 16), followed by ``q1``.
    ``k_p`` [1/s^2] and ``k_d`` [1/s] are positive.
    """
    root = complex(k_d * k_d - 4.0 * k_p) ** 0.5
    l1, l2 = (-k_d + root) / 2.0, (-k_d - root) / 2.0
    horizon = float(np.log(decay) / max(l1.real, l2.real))
    e0, v0 = np.asarray(q0, dtype=float) - q1, np.asarray(v0, dtype=float)
    count = 16
    while True:
        t = np.arange(1, count + 1) * (horizon / count)
        if abs(root) <= 1e-9 * k_d:
            decayed = np.exp(-0.5 * k_d * t)
            f, g = (1.0 + 0.5 * k_d * t) * decayed, t * decayed
        else:
            x1, x2 = np.exp(l1 * t), np.exp(l2 * t)
            f, g = ((l1 * x2 - l2 * x1) / (l1 - l2)).real, ((x1 - x2) / (l1 - l2)).real
        path = np.vstack([q0, q1 + f[:, None] * e0 + g[:, None] * v0, q1])
        if np.linalg.norm(np.diff(path, axis=0), axis=1).max() <= PATH_STEP:
            return path[1:]
        count *= 2


def _points(length: float) -> int:
    """Configurations per segment of ``length`` [rad] for :data:`PATH_STEP` spacing (at least 8)."""
    return max(8, int(np.ceil(length / PATH_STEP)))


def _legs_clearance(pm, q0, q1, V, obstacles, points: int) -> np.ndarray:
    """The clearance (M,) [m] of each path ``q0 -> V[m] -> q1`` at ``points`` configurations per segment."""
    s = (np.arange(1, points + 1) / points)[None, :, None]
    legs = np.concatenate([q0 + s * (V[:, None] - q0), V[:, None] + s * (q1 - V[:, None])], axis=1)
    return clearances(pm, legs.reshape(-1, len(q0)), obstacles).reshape(len(V), 2 * points).min(axis=1)


def distinct(Q: np.ndarray, reference: np.ndarray, separation: float, count: int) -> np.ndarray:
    """Up to ``count`` rows of ``Q`` (N, nq), nearest to ``reference`` first, pairwise ``separation`` apart.

    Greedy: in order of joint distance ``|q - reference|`` [rad], a row is kept when it is at least
    ``separation`` [rad] from every row kept so far.

    Returns:
        The indices kept (M,), ``M <= count``.

    """
    order = np.argsort(np.linalg.norm(Q - reference, axis=1), kind="stable")
    kept: list[int] = []
    for i in order:
        if len(kept) == count:
            break
        if all(np.linalg.norm(Q[i] - Q[j]) >= separation for j in kept):
            kept.append(int(i))
    return np.array(kept, dtype=int)
