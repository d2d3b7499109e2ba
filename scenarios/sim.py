"""The MuJoCo world of a scenario, stepped so that commanded joint accelerations are realized exactly.

Each control period the controller returns a joint acceleration ``qdd`` and :meth:`Simulator.step` holds it
over ``control_dt / physics_dt`` physics steps. In every physics step the motor torque is the inverse
dynamics of the command in MuJoCo's own terms,

    tau = M(q) qdd + c(q, v) - f_passive(q, v),

with ``c`` the Coriolis, centrifugal and gravity forces (``qfrc_bias``) and ``f_passive`` the URDF joint
damping (``qfrc_passive``). The model (:mod:`robots.mujoco_model`) integrates with explicit Euler and no
implicit damping, and nothing that would spoil the command: no contact forces, joint-limit or dry-friction
constraints, no torque clamping. The forward dynamics returns ``qdd`` and the step is

    v+ = v + dt qdd,    q+ = q + dt v+

to round-off (about 1e-13 rad/s^2). Limits are checked, not enforced: :meth:`Simulator.joint_limit_violations`
and :meth:`Simulator.torque_limit_violations` count them.

Each physics step is one pass of MuJoCo's pipeline: ``mj_step2`` (torque in, integrate) then ``mj_step1``
(kinematics, mass matrix, bias and passive forces at the new state), so between steps ``data`` is always
fresh at ``(q, v)``.

Obstacles are detected, never felt (:mod:`scenarios.contacts`): :meth:`Simulator.robot_obstacle_contacts`
runs MuJoCo's collision detection at the current state and lists every robot geom touching or penetrating
an obstacle, with its signed distance (negative = penetration depth); :meth:`Simulator.min_clearance` gives
the distance when there is none. :meth:`Simulator.collided` is the ground truth for a scenario's
"collided". Moving obstacles are mocap bodies posed with :meth:`Simulator.set_obstacle_pose`.

The runner's loop::

    sim = Simulator(robot, obstacles, moving=[1])
    for _ in range(control_steps(duration, sim.control_dt)):
        sim.set_obstacle_pose(1, position)          # moving obstacles first
        sim.step(flow.step(sim.q, sim.v))
        collided |= sim.collided()
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import mujoco
import numpy as np

from rmp.errors import NonFiniteError, RmpError, ShapeError
from rmp.geometry import Sphere
from robots.mujoco_model import EE_SITE, build_model, matrix_to_quat, obstacle_pose
from robots.robot import Robot
from scenarios.clock import StepTimer
from scenarios.contacts import FLOOR_INDEX, Contact, ContactQueries

__all__ = [
    "FLOOR_INDEX",
    "Contact",
    "SimulationError",
    "Simulator",
    "StepTimer",
    "control_steps",
    "joint_limit_violations",
]


#: the rotation :func:`obstacle_pose` gives an unrotated frame (a sphere's; read-only), and its quaternion
_UNROTATED = obstacle_pose(Sphere(np.zeros(3), 1.0))[1]
_UNROTATED_QUAT = matrix_to_quat(_UNROTATED)


class SimulationError(RmpError, ValueError):
    """A simulator set up or driven with invalid arguments; the message lists the valid choices."""


class Simulator(ContactQueries):
    """A robot among obstacles in MuJoCo, driven by commanded joint accelerations.

    Args:
        robot: the loaded robot (``robots.load(name)``).
        obstacles: ``rmp.geometry`` primitives, world frame; obstacle ``i`` is the geom ``obstacle_{i}``.
        moving: indices of the obstacles that move (mocap bodies); ``None`` for none.
        physics_dt: MuJoCo time step [s].
        control_dt: control period [s]; an integer multiple of ``physics_dt``.
        floor: add a floor plane at ``z = 0`` (contacts with it are reported with obstacle index -1).

    Raises:
        SimulationError: if a time step is not positive and finite, ``control_dt`` is not a multiple of
            ``physics_dt``.
        robots.mujoco_model.ObstacleError: if an obstacle is not a primitive or a ``moving`` index is out
            of range.

    """

    def __init__(
        self,
        robot: Robot,
        obstacles: Sequence = (),
        moving: Iterable[int] | None = None,
        physics_dt: float = 0.001,
        control_dt: float = 0.001,
        floor: bool = True,
    ):
        physics_dt, control_dt = float(physics_dt), float(control_dt)
        for name, value in (("physics_dt", physics_dt), ("control_dt", control_dt)):
            if not math.isfinite(value) or value <= 0.0:
                raise SimulationError(f"{name} must be a positive finite time [s], got {value}")
        ratio = control_dt / physics_dt
        substeps = round(ratio)
        if substeps < 1 or abs(ratio - substeps) > 1e-9 * ratio:
            raise SimulationError(
                f"control_dt={control_dt} s must be a positive integer multiple of physics_dt={physics_dt} s"
            )
        self._robot = robot
        self._obstacles = tuple(obstacles)
        self._moving = tuple(sorted(set(int(i) for i in (moving or ()))))
        self._model = build_model(robot, self._obstacles, floor=floor, moving=self._moving)
        self._model.opt.timestep = physics_dt
        self._data = mujoco.MjData(self._model)
        self._physics_dt, self._control_dt, self._substeps = physics_dt, control_dt, substeps
        self._qdd = np.zeros(robot.nv)
        self._ee = self._model.site(EE_SITE).id
        data = self._data
        self._qpos, self._qvel, self._ctrl = data.qpos, data.qvel, data.ctrl
        self._bias, self._passive = data.qfrc_bias, data.qfrc_passive
        self._site_xpos, self._site_xmat = data.site_xpos, data.site_xmat.reshape(-1, 3, 3)  # views
        self._mocap_pos, self._mocap_quat = data.mocap_pos, data.mocap_quat  # views, written every step
        self._index_geoms()
        self._contacts: list[Contact] | None = None
        self._kinematics_stale = False
        self.reset()

    # ------------------------------------------------------------------ state

    @property
    def robot(self) -> Robot:
        """The simulated robot."""
        return self._robot

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (see :mod:`robots.mujoco_model`)."""
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data, fresh at the current state (``qacc`` is the last realized acceleration)."""
        return self._data

    @property
    def obstacles(self) -> tuple:
        """The obstacle primitives the world was built with (initial poses)."""
        return self._obstacles

    @property
    def moving(self) -> tuple[int, ...]:
        """Indices of the moving (mocap) obstacles."""
        return self._moving

    @property
    def q(self) -> np.ndarray:
        """Joint positions [rad], shape ``(nq,)`` (a copy)."""
        return self._qpos.copy()

    @property
    def v(self) -> np.ndarray:
        """Joint velocities [rad/s], shape ``(nv,)`` (a copy)."""
        return self._qvel.copy()

    @property
    def t(self) -> float:
        """Simulated time since the last reset [s]."""
        return float(self._data.time)

    @property
    def tau(self) -> np.ndarray:
        """Motor torques of the last physics step [N m], shape ``(nv,)`` (a copy of ``data.ctrl``)."""
        return self._ctrl.copy()

    @property
    def qdd(self) -> np.ndarray:
        """The last commanded joint acceleration [rad/s^2], shape ``(nv,)`` (a copy; zero after reset)."""
        return self._qdd.copy()

    @property
    def physics_dt(self) -> float:
        """MuJoCo time step [s]."""
        return self._physics_dt

    @property
    def control_dt(self) -> float:
        """Control period [s]: the time one :meth:`step` advances."""
        return self._control_dt

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return self._substeps

    def reset(self, q=None, v=None) -> None:
        """Restart at time 0 from ``q`` [rad] (default ``robot.home``) and ``v`` [rad/s] (default zero).

        Obstacles go back to the poses they were built with.

        Raises:
            ShapeError: if ``q`` is not ``(nq,)`` or ``v`` not ``(nv,)``.
            NonFiniteError: if either contains NaN or infinity.

        """
        q = self._vector(self._robot.home if q is None else q, "q", self._robot.nq)
        v = self._vector(np.zeros(self._robot.nv) if v is None else v, "v", self._robot.nv)
        model, data = self._model, self._data
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q
        data.qvel[:] = v
        mujoco.mj_forward(model, data)
        self._qdd[:] = 0.0
        self._contacts = None
        self._kinematics_stale = False

    def step(self, qdd) -> None:
        """Advance one control period holding the joint acceleration ``qdd`` [rad/s^2], realized exactly.

        Raises:
            ShapeError: if ``qdd`` is not ``(nv,)``.
            NonFiniteError: if ``qdd`` contains NaN or infinity (nothing is changed), or if the state
                overflows.

        """
        qdd = np.asarray(qdd, dtype=float)
        if qdd.shape != self._qdd.shape:
            raise ShapeError("qdd", self._qdd.shape, qdd.shape)
        if not _all_finite(qdd):
            raise NonFiniteError(f"qdd must be finite, got {qdd}")
        model, data, tau = self._model, self._data, self._ctrl
        bias, passive = self._bias, self._passive
        self._qdd[:] = qdd
        for _ in range(self._substeps):
            mujoco.mj_mulM(model, data, tau, qdd)  # the motors' ctrl is the torque (gear 1)
            np.add(tau, bias, out=tau)
            np.subtract(tau, passive, out=tau)
            mujoco.mj_step2(model, data)
            mujoco.mj_step1(model, data)
        self._contacts = None
        self._kinematics_stale = False
        if not (_all_finite(self._qvel) and _all_finite(self._qpos)):
            raise NonFiniteError(f"the simulation diverged at t={data.time:.6f} s (q or v is not finite)")

    @staticmethod
    def _vector(value, what: str, size: int) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape != (size,):
            raise ShapeError(what, (size,), array.shape)
        if not _all_finite(array):
            raise NonFiniteError(f"{what} must be finite, got {array}")
        return array

    # ------------------------------------------------------------------ world

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the tool-centre site's world position [m], shape ``(3,)``, and rotation, ``(3, 3)``."""
        return self._site_xpos[self._ee].copy(), self._site_xmat[self._ee].copy()

    def set_obstacle_pose(self, index: int, position, rotation=None) -> None:
        """Move the moving obstacle ``index``: frame origin ``position`` [m], world-from-frame ``rotation``.

        The frame is the primitive's (:func:`robots.mujoco_model.obstacle_pose`): origin at its
        ``position`` (centre; capsule midpoint; plane point); ``rotation=None`` keeps the orientation.

        Raises:
            SimulationError: if ``index`` is not a moving obstacle (the message lists the moving ones).
            ShapeError, NonFiniteError: for a malformed position or rotation.

        """
        mocap = self._mocap.get(int(index))
        if mocap is None:
            raise SimulationError(
                f"obstacle {index} is not a moving obstacle; moving obstacles: {list(self._moving)}"
            )
        position = self._vector(position, "position", 3)
        self._mocap_pos[mocap] = position
        if rotation is _UNROTATED:  # a moving sphere, every step: known valid, converted once
            self._mocap_quat[mocap] = _UNROTATED_QUAT
        elif rotation is not None:
            rotation = np.asarray(rotation, dtype=float)
            if rotation.shape != (3, 3):
                raise ShapeError("rotation", (3, 3), rotation.shape)
            entries = np.ascontiguousarray(rotation).reshape(9)
            if not _all_finite(entries):
                raise NonFiniteError(f"rotation must be finite, got {rotation}")
            mujoco.mju_mat2Quat(self._mocap_quat[mocap], entries)  # matrix_to_quat, written in place
        self._contacts = None
        self._kinematics_stale = True

    def set_obstacle(self, index: int, obstacle) -> None:
        """Pose the moving obstacle ``index`` like the primitive ``obstacle`` (e.g. ``prim.moved(p)``).

        Only the pose is taken; the shape stays the one the world was built with.
        """
        position, rotation = obstacle_pose(obstacle)
        self.set_obstacle_pose(index, position, rotation)

    def obstacle_pose(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the current world position [m] and rotation of obstacle ``index``'s frame.

        Raises:
            SimulationError: if there is no obstacle ``index``.

        """
        if not 0 <= int(index) < len(self._obstacles):
            raise SimulationError(f"no obstacle {index}; valid indices: 0..{len(self._obstacles) - 1}")
        self._refresh_kinematics()
        geom = self._obstacle_geoms[index]
        return self._data.geom_xpos[geom].copy(), self._data.geom_xmat[geom].reshape(3, 3).copy()

    def _refresh_kinematics(self) -> None:
        if self._kinematics_stale:
            mujoco.mj_kinematics(self._model, self._data)
            self._kinematics_stale = False

    # ------------------------------------------------------------------ limits

    def joint_limit_violations(self, q=None, tolerance: float = 0.0) -> int:
        """Return how many joints of ``q`` (default: the current state) are outside the robot's limits."""
        return joint_limit_violations(self._robot, self._data.qpos if q is None else q, tolerance)

    def torque_limit_violations(self) -> int:
        """Return how many joints' last torque exceeds ``robot.tau_max`` in magnitude (not enforced)."""
        return int(np.count_nonzero(np.abs(self._ctrl) > self._robot.tau_max))


def _all_finite(x: np.ndarray) -> bool:
    """Return whether every entry of ``x`` is finite (a finite ``x . x`` proves it; else check each)."""
    return math.isfinite(x.dot(x)) or bool(np.isfinite(x).all())


def joint_limit_violations(robot: Robot, q, tolerance: float = 0.0) -> int:
    """Return the number of joints with ``q_i < q_min_i - tolerance`` or ``q_i > q_max_i + tolerance``.

    Raises:
        ShapeError: if ``q`` is not ``(nq,)``.

    """
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.nq,):
        raise ShapeError("q", (robot.nq,), q.shape)
    outside = (q < robot.q_min - tolerance) | (q > robot.q_max + tolerance) | ~np.isfinite(q)
    return int(np.count_nonzero(outside))


def control_steps(duration: float, control_dt: float) -> int:
    """Return the number of control periods that cover ``duration`` [s] (rounded up, round-off tolerant).

    Raises:
        SimulationError: if ``duration`` is negative or ``control_dt`` not positive.

    """
    if not math.isfinite(control_dt) or control_dt <= 0.0:
        raise SimulationError(f"control_dt must be a positive finite time [s], got {control_dt}")
    if not math.isfinite(duration) or duration < 0.0:
        raise SimulationError(f"duration must be a non-negative finite time [s], got {duration}")
    return math.ceil(duration / control_dt - 1e-9)
