"""How a scenario's arm is driven: exact torque realization, or position servos tracking targets.

``actuation = "torque"`` (the default) is :class:`scenarios.sim.Simulator`: the commanded acceleration is
realized exactly by inverse-dynamics torques.

``actuation = "position"`` is :class:`PositionSimulator`: each joint's motor becomes a MuJoCo position servo
with velocity feedback, as on a position-controlled arm, tracking the :class:`rmp.Controller`'s targets
``(q_ref, v_ref)`` held over the control period::

    tau_i = kp_i (q_ref_i - q_i) + kv_i (v_ref_i - v_i) + c_i(q, v),

with ``c = qfrc_bias`` the gravity, Coriolis and centrifugal forces, which the drive compensates from its
model as arm controllers do. Each joint also gets the reflected inertia of a geared drive, ``armature`` =
:data:`ARMATURE_KGM2` (a rotor of about 1e-5 kg m^2 behind a 100:1 gear), which a position-controlled arm
has and which keeps the light wrist joints from being thrown about by the heavy ones. In MuJoCo terms the
actuator is affine: ``gain = kp``, ``bias = (0, -kp, -kv)`` and ``ctrl = q_ref + (kv / kp) v_ref``; the
model compensates ``c`` through ``qfrc_applied``. The gains give every joint the same closed-loop
bandwidth, critically damped, scaled by its inertia at the start configuration (the diagonal of the
joint-space inertia ``M(q0)`` with the armature)::

    kp_i = m_i w^2,   kv_i = 2 zeta m_i w,   w = 2 pi f,   f = 20 Hz,   zeta = 1.

On the Panda at home that is ``kp`` from 2.6e4 (joint 2) to 1.7e3 N m/rad (joint 7), ``kv`` from 416 to
27 N m s/rad; on the UR5 ``kp`` from 4.3e4 to 1.9e3 N m/rad. The servo's velocity feedback is integrated
implicitly (MuJoCo's ``implicitfast`` integrator), as a drive's inner loop would be, so even the light wrist
joints are stable at 1 kHz.
"""

from __future__ import annotations

import math
from typing import Literal

import mujoco
import numpy as np

from rmp.errors import NonFiniteError, ShapeError
from scenarios.sim import SimulationError, Simulator

Actuation = Literal["torque", "position"]
ACTUATIONS: tuple[str, ...] = ("torque", "position")

#: servo bandwidth [Hz] and damping ratio of :class:`PositionSimulator`
BANDWIDTH_HZ = 20.0
DAMPING_RATIO = 1.0
#: reflected drive inertia added to every joint [kg m^2]
ARMATURE_KGM2 = 0.1


def servo_gains(
    model: mujoco.MjModel,
    q0: np.ndarray,
    bandwidth_hz: float = BANDWIDTH_HZ,
    damping_ratio: float = DAMPING_RATIO,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(kp, kv)`` (nv,) [N m/rad, N m s/rad] of the servos at configuration ``q0`` (module docs)."""
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    inertia = np.diag(dense)
    w = 2.0 * math.pi * bandwidth_hz
    return inertia * w**2, 2.0 * damping_ratio * inertia * w


class PositionSimulator(Simulator):
    """A :class:`~scenarios.sim.Simulator` whose joints are position/velocity servos (module docstring).

    ``robot``, ``obstacles``, ``moving``, ``physics_dt``, ``control_dt`` and ``floor`` are as for
    :class:`~scenarios.sim.Simulator`.

    Args:
        q0: configuration the gains are scaled at (default ``robot.home``).
        bandwidth_hz: servo bandwidth [Hz].
        damping_ratio: servo damping ratio.

    """

    def __init__(
        self,
        robot,
        obstacles=(),
        moving=None,
        physics_dt=0.001,
        control_dt=0.001,
        floor=True,
        *,
        q0=None,
        bandwidth_hz: float = BANDWIDTH_HZ,
        damping_ratio: float = DAMPING_RATIO,
    ):
        super().__init__(robot, obstacles, moving, physics_dt, control_dt, floor)
        if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0 and math.isfinite(damping_ratio)):
            raise SimulationError(f"bandwidth_hz must be > 0, got {bandwidth_hz}")
        model = self.model
        model.dof_armature[:] += ARMATURE_KGM2
        q0 = robot.home if q0 is None else np.asarray(q0, dtype=float)
        self.kp, self.kv = servo_gains(model, q0, bandwidth_hz, damping_ratio)
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        for i in range(model.nu):
            model.actuator_gaintype[i] = mujoco.mjtGain.mjGAIN_FIXED
            model.actuator_biastype[i] = mujoco.mjtBias.mjBIAS_AFFINE
            model.actuator_gainprm[i, :] = 0.0
            model.actuator_biasprm[i, :] = 0.0
            model.actuator_gainprm[i, 0] = self.kp[i]
            model.actuator_biasprm[i, 1] = -self.kp[i]
            model.actuator_biasprm[i, 2] = -self.kv[i]
        self._lead = self.kv / self.kp
        self._q_ref = np.zeros(robot.nq)
        self.reset()

    def reset(self, q=None, v=None) -> None:
        """Restart like :meth:`Simulator.reset`; the servos then hold the start configuration."""
        super().reset(q, v)
        if hasattr(self, "_lead"):
            self._q_ref = self._data.qpos.copy()
            self._ctrl[:] = self._q_ref + self._lead * self._data.qvel
            self._data.qfrc_applied[:] = self._bias

    @property
    def q_ref(self) -> np.ndarray:
        """The position target the servos track [rad] (a copy)."""
        return self._q_ref.copy()

    def step(self, qdd) -> None:
        """Not available: a position-controlled arm takes targets (:meth:`step_targets`)."""
        raise SimulationError("a position-actuated simulator takes targets: use step_targets(q, v)")

    def step_targets(self, q_ref, v_ref, qdd=None) -> None:
        """Advance one control period with the servos tracking ``q_ref`` [rad] and ``v_ref`` [rad/s].

        ``qdd`` (optional) is only recorded as :attr:`qdd` (the acceleration that led to the targets).

        Raises:
            ShapeError: if a target has the wrong shape.
            NonFiniteError: if a target is not finite (nothing is changed), or the state overflows.

        """
        q_ref, v_ref = np.asarray(q_ref, dtype=float), np.asarray(v_ref, dtype=float)
        if q_ref.shape != self._q_ref.shape:
            raise ShapeError("q_ref", self._q_ref.shape, q_ref.shape)
        if v_ref.shape != self._qdd.shape:
            raise ShapeError("v_ref", self._qdd.shape, v_ref.shape)
        if not (np.all(np.isfinite(q_ref)) and np.all(np.isfinite(v_ref))):
            raise NonFiniteError("position and velocity targets must be finite")
        self._q_ref[:] = q_ref
        if qdd is not None:
            self._qdd[:] = qdd
        model, data, applied = self._model, self._data, self._data.qfrc_applied
        np.multiply(self._lead, v_ref, out=self._ctrl)
        self._ctrl += q_ref
        for _ in range(self._substeps):
            applied[:] = self._bias  # the drive's gravity and Coriolis compensation
            mujoco.mj_step2(model, data)
            mujoco.mj_step1(model, data)
        self._contacts = None
        self._kinematics_stale = False
        if not (np.all(np.isfinite(self._qvel)) and np.all(np.isfinite(self._qpos))):
            raise NonFiniteError(f"the simulation diverged at t={data.time:.6f} s (q or v is not finite)")


def make_simulator(actuation: str, robot, obstacles, *, moving, physics_dt, control_dt, q0=None) -> Simulator:
    """The simulator of ``actuation`` (``"torque"`` or ``"position"``).

    Raises:
        SimulationError: for another actuation (the message lists the valid ones).

    """
    if actuation == "torque":
        return Simulator(robot, obstacles, moving=moving, physics_dt=physics_dt, control_dt=control_dt)
    if actuation == "position":
        return PositionSimulator(
            robot, obstacles, moving=moving, physics_dt=physics_dt, control_dt=control_dt, q0=q0
        )
    raise SimulationError(f"unknown actuation {actuation!r}; valid: {', '.join(ACTUATIONS)}")


def apply(sim: Simulator, command) -> None:
    """Drive ``sim`` one control period with an :class:`rmp.Command`: its ``qdd`` or its targets."""
    if isinstance(sim, PositionSimulator):
        sim.step_targets(command.q, command.v, command.qdd)
    else:
        sim.step(command.qdd)
