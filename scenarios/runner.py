"""The simulation loop of a scenario: flow -> commanded acceleration -> MuJoCo, with metrics and time series.

Every control period ``dt`` (``control_dt_s``):

1. moving obstacles are placed at their pose at time ``t`` in MuJoCo, and the collision leaf gets the same
   primitives (with their velocities, unless the scenario's faults make it ``blind``);
2. the measured state, after the scenario's faults (:mod:`scenarios.faults`: latency, noise), goes to the
   :class:`rmp.Controller`, which steps the flow and returns ``cmd`` (timed); a dropped tick skips this and
   the drive holds the last command;
3. the simulator (:mod:`scenarios.actuation`) realizes ``cmd.qdd`` exactly (``actuation = "torque"``) or its
   servos track ``cmd.q, cmd.v`` (``"position"``) over the period (``physics_dt_s`` substeps);
4. at the new state the tool pose is compared with the active target (position and, if asked, orientation),
   and MuJoCo's robot-obstacle contacts are read (penetration = collision); every few steps the true
   clearance of the collision meshes is measured (:mod:`scenarios.true_clearance`).

With ``[[cameras]]``, each camera tick renders a depth image before the step and the collision leaf gets
its point cloud in place of the obstacles (:mod:`scenarios.cameras`).

Settling: the last target is done once it has stayed within tolerance for ``max(hold_s of the target,
scenario hold_s)`` (default 0.2 s) without interruption; leaving the tolerance restarts the hold. The loop
ends then or at ``duration_s``; ``time_to_target_s`` is still the first arrival and
``final_position_error_m`` the error at the end. Ctrl-C stops it cleanly: :func:`run_scenario` returns what
ran, with ``interrupted=True``.

Before the loop, a few ticks of a throwaway controller on a throwaway copy of the flow (and one true-clearance
query) compile the kernels if this is their first use (see :mod:`rmp.kernels`), so that compilation never
counts in the step times or the real-time factor;
the cameras' offscreen OpenGL context is made before the loop too. The per-step bookkeeping is kept to
writes into preallocated rows (static obstacles' positions are filled in once at the end) and the true
clearance costs a few coal calls (the search is ordered by capsule bounds; the minimum is exact).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from rmp.errors import RmpError
from scenarios.build import Setup, build_flow
from scenarios.metrics import summarize
from scenarios.progress import GoalTracker
from scenarios.schema import Scenario

#: Simulated-time interval between two "dominant leaf" evaluations for observers [s] (30 Hz).
DOMINANT_PERIOD_S = 1.0 / 30.0


@dataclass
class RunResult:
    """What a run produced.

    Attributes:
        metrics: the metrics (keys :data:`scenarios.metrics.METRIC_KEYS`).
        series: time series, one row per control step: ``t`` (T,) [s], ``q`` (T, nq), ``v`` (T, nv),
            ``qdd`` (T, nv) commanded, ``ee_position`` (T, 3), ``ee_rotation`` (T, 3, 3),
            ``position_error`` (T,) [m], ``orientation_error`` (T,) [rad], ``clearance`` (T,) [m],
            ``contact`` (T,) bool, ``active_target`` (T,), ``step_us`` (T,), ``obstacle_positions``
            (T, n_obstacles, 3), ``true_clearance`` (T,) [m] (the collision meshes by coal, every
            :data:`scenarios.true_clearance.DEFAULT_EVERY` steps, NaN between); the state rows are *after*
            each step.
        scenario: the scenario that ran.
        resolver: the resolver name.
        seed: the seed.
        interrupted: the run was stopped by Ctrl-C.
        error: the controller error that stopped the run, if any.

    """

    metrics: dict
    series: dict[str, np.ndarray]
    scenario: Scenario
    resolver: str
    seed: int
    interrupted: bool = False
    error: str | None = None
    extra: dict = field(default_factory=dict)

    def q_at(self, t: float) -> np.ndarray:
        """Joint configuration recorded closest to simulated time ``t`` [s] (the last one if beyond)."""
        times = self.series["t"]
        if times.size == 0:
            return self.extra["q0"].copy()
        index = int(np.clip(np.searchsorted(times, t), 0, times.size - 1))
        if index > 0 and abs(times[index - 1] - t) <= abs(times[index] - t):
            index -= 1
        return self.series["q"][index].copy()


class _Recorder:
    """Preallocated per-step arrays, truncated to the steps that ran.

    The loop writes row ``k`` of each array in place. Obstacle positions are written per step only for the
    moving obstacles; the static ones are filled in once, in :meth:`series`.
    """

    def __init__(self, steps: int, nq: int, nv: int, obstacles: Sequence, moving: Sequence[int]):
        self.count = 0
        self.t = np.zeros(steps)
        self.q = np.zeros((steps, nq))
        self.v = np.zeros((steps, nv))
        self.qdd = np.zeros((steps, nv))
        self.ee_position = np.zeros((steps, 3))
        self.ee_rotation = np.zeros((steps, 3, 3))
        self.position_error = np.zeros(steps)
        self.orientation_error = np.zeros(steps)
        self.clearance = np.zeros(steps)
        self.contact = np.zeros(steps, dtype=bool)
        self.active_target = np.zeros(steps, dtype=int)
        self.step_us = np.zeros(steps)
        self.obstacle_positions = np.zeros((steps, len(obstacles), 3))
        self.true_clearance = np.full(steps, np.nan)
        self._static = [(i, ob.position) for i, ob in enumerate(obstacles) if i not in set(moving)]

    def series(self, has_obstacles: bool) -> dict[str, np.ndarray]:
        n = self.count
        out = {key: getattr(self, key)[:n].copy() for key in SERIES_KEYS}
        for i, position in self._static:
            out["obstacle_positions"][:, i] = position
        if not has_obstacles:
            out["clearance"] = np.full(n, np.inf)
        return out


#: the keys of :attr:`RunResult.series`, in order
SERIES_KEYS = (
    "t",
    "q",
    "v",
    "qdd",
    "ee_position",
    "ee_rotation",
    "position_error",
    "orientation_error",
    "clearance",
    "contact",
    "active_target",
    "step_us",
    "obstacle_positions",
    "true_clearance",
)


def _dominant(flow, q, v) -> str | None:
    """Name of the leaf with the largest pulled-back force norm at ``(q, v)``, or ``None``."""
    try:
        report = flow.evaluate(q, v)
    except Exception:  # noqa: BLE001 - a diagnostic only, never fatal
        return None
    dominant = getattr(report, "dominant", None)
    if callable(dominant):
        dominant = dominant()
    return dominant if isinstance(dominant, str) or dominant is None else str(dominant)


#: controller ticks of the warm-up: the first samples the state, the next ones blend and step
WARM_UP_TICKS = 3


def _warm_up(scenario: Scenario, resolver: str | None, seed: int, setup: Setup, dt: float) -> None:
    """Tick a controller on a fresh copy of the flow at the start: compiles kernels on first use.

    No side effect on ``setup``: the copy, its controller and their state are thrown away.
    """
    from rmp.controller import Controller

    controller = Controller(build_flow(scenario, resolver=resolver, seed=seed).flow, dt)
    controller.reset(setup.q0)
    zero = np.zeros(setup.robot.nv)
    for k in range(WARM_UP_TICKS):
        controller.update(setup.q0, zero, k * dt, now=k * dt)  # never raises; the real loop reports errors


def run_scenario(
    scenario: Scenario,
    *,
    resolver: str | None = None,
    seed: int | None = None,
    duration: float | None = None,
    observers: Sequence = (),
    setup: Setup | None = None,
    actuation: str | None = None,
) -> RunResult:
    """Simulate ``scenario`` and return its metrics and time series.

    Args:
        scenario: a validated scenario (:func:`scenarios.schema.load_scenario`).
        resolver: resolver name replacing the scenario's.
        seed: seed replacing the scenario's (seeds numpy's global generator and seeded resolvers).
        duration: simulated duration [s] replacing ``duration_s``.
        observers: :class:`scenarios.observer.RunObserver` objects; ``close()`` is always called. An observer
            whose ``update`` raises is reported once on stderr and dropped.
        setup: a prebuilt :func:`scenarios.build.build_flow` result (otherwise built here).
        actuation: ``"torque"`` or ``"position"`` replacing the scenario's.

    Returns:
        The :class:`RunResult`; ``interrupted`` is set if Ctrl-C stopped the loop, ``error`` if the
        flow (the controller then brakes) or the simulator raised an :class:`~rmp.errors.RmpError`.
        ``extra["statuses"]`` counts the controller's statuses and the dropped ticks.

    """
    from rmp.controller import Controller
    from scenarios.actuation import apply, make_simulator
    from scenarios.cameras import DepthCameras
    from scenarios.faults import FaultInjector
    from scenarios.sim import control_steps
    from scenarios.strikes import obstacle_strikes
    from scenarios.true_clearance import DEFAULT_EVERY, TrueClearance

    seed = scenario.seed if seed is None else int(seed)
    setup = setup or build_flow(scenario, resolver=resolver, seed=seed)
    np.random.seed(seed)
    robot, flow, goals = setup.robot, setup.flow, setup.goals
    duration_s = scenario.duration_s if duration is None else float(duration)
    sim = make_simulator(
        actuation or scenario.actuation,
        robot,
        setup.obstacles,
        moving=sorted(setup.motions),
        physics_dt=scenario.physics_dt_s,
        control_dt=scenario.control_dt_s,
        q0=setup.q0,
    )
    sim.reset(setup.q0)
    truth, cameras = TrueClearance(robot, setup.obstacles), None
    dt = sim.control_dt
    _warm_up(scenario, resolver, seed, setup, dt)
    truth(setup.q0)  # its first call loads the bounds' kernel; the result is not kept
    controller = Controller(flow, dt)
    controller.reset(setup.q0)
    flow.plan()  # packed at set-up, not in the loop (a mesh's distance grid is megabytes)
    faults = scenario.faults
    injector = FaultInjector(faults, seed)
    steps = control_steps(duration_s, dt)
    obstacles = list(setup.obstacles)
    record = _Recorder(steps, robot.nq, robot.nv, obstacles, sorted(setup.motions))
    holds = [g.hold_s for g in goals]
    holds[-1] = max(holds[-1], scenario.hold_s)
    tracker = GoalTracker(holds)
    tol_p, tol_o = scenario.tolerance.position_m, scenario.tolerance.orientation_rad
    asks_orientation = any(g.has_orientation for g in goals)
    setup.set_goal(0)
    live = list(observers)
    for observer in live:
        observer.start(robot, tuple(obstacles), [(g.position.copy(), g.rotation) for g in goals], duration_s)
    interrupted, error = False, None
    dominant, next_dominant = None, 0.0
    position_error = orientation_error = 0.0
    position, rotation = sim.ee_pose()
    command, statuses = None, dict.fromkeys(("ok", "stale", "invalid", "braking", "dropped"), 0)
    collision_leaf, qpos, qvel = setup.collision_leaf, sim.data.qpos, sim.data.qvel
    motions, seeing = list(setup.motions.items()), bool(scenario.cameras)
    faulty, blind = faults.any, faults.blind
    leaves = (setup.detour_leaf, setup.body_detour_leaf, setup.posture_leaf)
    proposals = [] if seeing else [leaf for leaf in leaves if leaf is not None]
    clock = time.perf_counter_ns
    wall_start = None
    try:
        if seeing:  # set-up (an offscreen OpenGL context), not loop time
            cameras = DepthCameras(sim.model, scenario.cameras)
        wall_start = time.perf_counter()
        for k in range(steps):
            t = k * dt
            if motions:
                for i, motion in motions:
                    centre, velocity = motion.state(t)
                    obstacles[i] = obstacles[i].moved(centre, np.zeros(3) if blind else velocity)
                    sim.set_obstacle(i, obstacles[i])
                    truth.move(i, obstacles[i])
                    if not seeing:  # one packed row rewritten, the same steps as a full update
                        collision_leaf.move_obstacle(i, obstacles[i])
                for proposal in proposals:
                    proposal.update(obstacles)
            if cameras is not None:  # the flow sees the obstacles only through the cameras' clouds
                if cameras.due(t):
                    collision_leaf.update([cameras.capture(sim.data, t)])
            if faulty:
                q_m, v_m, t_m = injector.measure(sim.q, sim.v, sim.t)
            else:  # what the injector measures without faults: the state itself
                q_m, v_m, t_m = qpos.copy(), qvel.copy(), sim.t
            if command is not None and faulty and injector.drop():
                statuses["dropped"] += 1
                step_us = np.nan
            else:
                start = clock()
                command = controller.update(q_m, v_m, t_m, now=sim.t)
                step_us = (clock() - start) * 1e-3
                statuses[command.status] += 1
                if error is None and controller.error is not None:
                    error = controller.error
            clearance = collision_leaf.last_min_distance if collision_leaf is not None else np.inf
            apply(sim, command)
            now = sim.t
            position, rotation = sim.ee_pose()
            goal = goals[min(tracker.active, len(goals) - 1)]
            offset = position - goal.position
            position_error = math.sqrt(offset.dot(offset))  # np.linalg.norm's arithmetic
            oriented = goal.has_orientation
            orientation_error = goal.orientation_error(rotation) if oriented else 0.0
            within = position_error <= tol_p and (not oriented or orientation_error <= tol_o)
            active = tracker.active
            if tracker.update(now, within) and not tracker.done:
                setup.set_goal(tracker.active)
            record.t[k], record.q[k], record.v[k], record.qdd[k] = now, qpos, qvel, command.qdd
            record.ee_position[k], record.ee_rotation[k] = position, rotation
            record.position_error[k], record.orientation_error[k] = position_error, orientation_error
            record.clearance[k], record.active_target[k], record.step_us[k] = clearance, active, step_us
            record.contact[k] = sim.collided() if obstacles else False
            for i, _ in motions:
                record.obstacle_positions[k, i] = obstacles[i].position
            record.count = k + 1
            if k % DEFAULT_EVERY == 0 or tracker.done:
                record.true_clearance[k] = truth(qpos)
            if live:
                if sim.t >= next_dominant:
                    dominant, next_dominant = _dominant(flow, sim.q, sim.v), sim.t + DOMINANT_PERIOD_S
                for observer in list(live):
                    try:
                        observer.update(sim.t, sim.q, tuple(obstacles), position, tracker.active, dominant)
                    except Exception as failure:  # noqa: BLE001 - a broken viewer must not end the run
                        print(
                            f"warning: observer {type(observer).__name__} failed ({failure}); dropped",
                            file=sys.stderr,
                        )
                        live.remove(observer)
            if tracker.done:
                break
    except KeyboardInterrupt:
        interrupted = True
    except RmpError as failure:
        error = f"{type(failure).__name__}: {failure}"
    finally:
        wall_s = 0.0 if wall_start is None else time.perf_counter() - wall_start
        if cameras is not None:
            cameras.close()
        for observer in observers:
            try:
                observer.close()
            except Exception as failure:  # noqa: BLE001
                print(
                    f"warning: observer {type(observer).__name__} failed to close ({failure})",
                    file=sys.stderr,
                )
    series = record.series(bool(obstacles))
    strikes = obstacle_strikes(robot, setup.obstacles, setup.motions, series, dt) if setup.motions else 0
    metrics = summarize(
        series=series,
        robot=robot,
        done=tracker.done and error is None,
        time_to_target_s=tracker.time_to_target_s,
        final_position_error_m=position_error,
        final_orientation_error_rad=orientation_error if asks_orientation else None,
        wall_s=wall_s,
        sim_s=float(series["t"][-1]) if series["t"].size else 0.0,
        obstacle_strikes=strikes,
    )
    return RunResult(
        metrics=metrics,
        series=series,
        scenario=scenario,
        resolver=setup.resolver_name,
        seed=seed,
        interrupted=interrupted,
        error=error,
        extra={
            "q0": setup.q0.copy(),
            "targets_done": min(tracker.active, len(goals)),
            "statuses": statuses,
            "actuation": actuation or scenario.actuation,
            "camera_cloud": None if cameras is None else cameras.last,
            "camera_frames": 0 if cameras is None else cameras.frames,
        },
    )
