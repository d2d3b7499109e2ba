"""Per-step timings of ``flow.step`` on the Panda: the numbers behind ``rmp bench step``.

Cases:
- ``kinematics``: Pinocchio's kinematics pass alone (the floor every step pays);
- ``reach``: target + joint limits + damping;
- ``reach_node`` / ``reach_node_fd``: ``reach`` + a barrier leaf on a user :class:`rmp.maps.Node` (the tool's
  height over a tilted table, ``psi`` and ``J`` in numpy), with ``J_dot`` given / left to the default
  difference of ``J``: what one user node costs;
- ``reach_avoid``: ``reach`` + collision avoidance of all control spheres against N sphere obstacles
  (N = 5 is the headline case; the obstacle sweep gives the cost per added obstacle);
- ``reach_box``, ``reach_cloud``, ``reach_mesh``, ``cloud_update``: one obstacle as a box, a point cloud and a
  triangle mesh, and the cost of a new cloud frame (:mod:`scenarios.world_bench`);
- ``wasserstein_S``: ``reach_avoid`` with 5 obstacles where S leaves are stochastic (exploration noise on the
  tool target, a second target on the wrist, a tool-axis target and the posture), resolved by
  :class:`rmp.Wasserstein` with K samples (the ``samples`` key of those rows holds K, ``obstacles`` is 5);
- ``batch``: :meth:`rmp.Flow.step_batch` on the ``reach_avoid`` flow (5 obstacles, each resolver that
  batches) for B = 1, 16, 64, 256 states per call: the ``batch`` key holds B, the times are per state, and
  ``speedup`` is the single-step median over the per-state median; ``batch_threads`` the same for B = 256,
  1024, 4096 with one thread per available core (``threads=None``);
- ``self_collision``: ``reach`` + self-collision avoidance (every SRDF-allowed link pair of the Panda; the
  culled map, :class:`rmp.maps.CulledPairDistance`) at the states near home;
  ``self_collision_near`` the same at seeded states where at least one link pair is within the leaf's
  radius (the compiled GJK runs there, and coal on the overlapping pairs); ``self_collision_coal`` and
  ``self_collision_coal_near`` the same with the all-pairs map (:class:`rmp.maps.GeometryPairDistance`,
  coal on every pair every step). The leaf's own cost is the row minus ``reach``;
- ``suite_METHOD``: the flow the trap and clutter suites run for a Wasserstein method of
  :data:`scenarios.traps.METHODS` (every leaf of the scenario and its proposal leaves) on a trap scenario,
  from states near the wall where a proposal leaf is active (``samples`` holds K, ``obstacles`` the trap's
  obstacle count);
- ``posture_solve``: one solve of the posture proposal's collision-free IK postures on that trap
  (``samples`` holds the number of IK starts), the time a control step takes once per target when the
  arm is first stuck.

States are drawn once (seeded) around the home pose, and each timed call steps through them, so caches see
realistic variation. Times are per call, from ``time.perf_counter_ns``, after a warm-up.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass

import numpy as np

import rmp
import robots

OBSTACLE_COUNTS = (1, 5, 10, 20, 50)
SAMPLE_COUNTS = (16, 32, 64)
STOCHASTIC_COUNTS = (1, 2, 4)
BATCH_SIZES = (1, 16, 64, 256)
#: batch sizes of the ``batch_threads`` rows (``threads=None`` splits from 2 x 512 states on)
THREAD_BATCH_SIZES = (256, 1024, 4096)


@dataclass(frozen=True)
class BenchRow:
    """One timed case."""

    case: str
    resolver: str
    obstacles: int
    median_us: float
    p90_us: float
    samples: int | None = None
    batch: int | None = None
    speedup: float | None = None

    def as_dict(self) -> dict:
        """The row as a JSON-ready dict (keys ``case, resolver, obstacles, median_us, p90_us``).

        Rows of the Wasserstein resolver also have ``samples``, its support points per leaf; batch rows
        ``batch`` (states per call) and ``speedup`` (over single steps).
        """
        return {key: value for key, value in asdict(self).items() if value is not None}


def bench_obstacles(count: int, seed: int = 0) -> list[rmp.Sphere]:
    """``count`` sphere obstacles around the Panda's workspace, within reach of its control spheres."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.1, 0.45, count)
    angle = rng.uniform(-np.pi, np.pi, count)
    centers = np.stack([radius * np.cos(angle), radius * np.sin(angle), rng.uniform(0.2, 0.9, count)], axis=1)
    centers[:, 0] += 0.25
    return [rmp.Sphere(c, r) for c, r in zip(centers, rng.uniform(0.03, 0.08, count), strict=True)]


def states(robot, count: int = 64, seed: int = 0):
    """Seeded states near home (|dq| <= 0.3 rad, |v| <= 0.5 rad/s)."""
    rng = np.random.default_rng(seed)
    q = robot.home + rng.uniform(-0.3, 0.3, (count, robot.nv))
    return np.clip(q, robot.q_min, robot.q_max), rng.uniform(-0.5, 0.5, (count, robot.nv))


def time_calls(fn: Callable[[int], object], calls: int, warmup: int = 200) -> tuple[float, float]:
    """Median and 90th percentile [us] of ``fn(i)`` over ``calls`` calls."""
    for i in range(warmup):
        fn(i)
    samples = np.empty(calls)
    clock = time.perf_counter_ns
    for i in range(calls):
        start = clock()
        fn(i)
        samples[i] = clock() - start
    return float(np.median(samples)) / 1e3, float(np.percentile(samples, 90)) / 1e3


def reach_flow(robot, resolver, obstacles: int | None):
    """The benchmarked flow: target, joint limits, damping, and collision avoidance if ``obstacles``."""
    leaves = [
        rmp.leaves.Target(robot.ee_frame, [0.5, 0.2, 0.4]),
        rmp.leaves.JointLimits(),
        rmp.leaves.Damping(),
    ]
    if obstacles is not None:
        leaves.append(rmp.leaves.CollisionAvoidance(bench_obstacles(obstacles)))
    return rmp.Flow(robot, resolver=resolver, leaves=leaves)


def node_flow(robot, resolver, default_jdot: bool = False):
    """``reach`` plus a barrier on a 1-D user node: the tool's height over a table tilted by 15 degrees."""
    normal = np.array([0.0, -np.sin(0.26), np.cos(0.26)])
    corner = np.array([0.5, 0.0, 0.2])
    height = rmp.maps.Node(
        rmp.maps.FramePosition(robot.ee_frame),
        lambda x: normal @ (x - corner),
        lambda x: normal[None, :],
        None if default_jdot else (lambda x, xd: np.zeros((1, 3))),
        name="tool_height",
    )
    flow = reach_flow(robot, resolver, None)
    flow.add(rmp.leaves.DistancePolicy(height, name="above_table"))
    return flow


RESOLVER_FACTORIES: dict[str, Callable[[], object]] = {
    "deterministic": rmp.Deterministic,
    "constrained": lambda: rmp.Constrained(dt=0.001),
}


def stochastic_flow(robot, stochastic: int, samples: int):
    """The ``reach_avoid`` flow (5 obstacles) with ``stochastic`` noisy leaves.

    Resolved by :class:`rmp.Wasserstein` with ``samples`` support points and the ``"mode"`` output.
    """
    noisy = [
        rmp.leaves.Noisy(rmp.leaves.Target(robot.ee_frame, [0.5, 0.2, 0.4]), 1.0),
        rmp.leaves.Noisy(rmp.leaves.Target("panda_link6", [0.4, 0.1, 0.5], max_metric_scalar=100.0), 1.0),
        rmp.leaves.Noisy(rmp.leaves.OrientationTarget(robot.ee_frame, axis=[0, 0, -1]), 0.5),
        rmp.leaves.Noisy(rmp.leaves.CSpaceTarget(), 0.5),
    ][:stochastic]
    leaves = [*noisy, rmp.leaves.JointLimits(), rmp.leaves.Damping()]
    leaves.append(rmp.leaves.CollisionAvoidance(bench_obstacles(5)))
    return rmp.Flow(robot, resolver=rmp.Wasserstein(n_samples=samples, output="mode", seed=0), leaves=leaves)


def run(calls: int = 2000, resolvers: Iterable[str] = tuple(RESOLVER_FACTORIES), counts=OBSTACLE_COUNTS):
    """Time every case; yields :class:`BenchRow` as each finishes."""
    robot = robots.load("panda")
    qs, vs = states(robot)
    n = len(qs)
    kin = rmp.Kinematics(robot.model)
    yield BenchRow("kinematics", "-", 0, *time_calls(lambda i: kin.compute(qs[i % n], vs[i % n]), calls))
    for name in resolvers:
        flow = reach_flow(robot, RESOLVER_FACTORIES[name](), None)
        yield BenchRow("reach", name, 0, *time_calls(lambda i, f=flow: f.step(qs[i % n], vs[i % n]), calls))
        for case, default_jdot in (("reach_node", False), ("reach_node_fd", True)):
            flow = node_flow(robot, RESOLVER_FACTORIES[name](), default_jdot)
            yield BenchRow(case, name, 0, *time_calls(lambda i, f=flow: f.step(qs[i % n], vs[i % n]), calls))
        for count in counts:
            flow = reach_flow(robot, RESOLVER_FACTORIES[name](), count)
            stats = time_calls(lambda i, f=flow: f.step(qs[i % n], vs[i % n]), calls)
            yield BenchRow("reach_avoid", name, count, *stats)
    yield from batch_rows(robot, resolvers, calls)
    from scenarios import world_bench

    yield from world_bench.run(robot, qs, vs, calls, time_calls, reach_flow, BenchRow)
    for stochastic in STOCHASTIC_COUNTS:
        for samples in SAMPLE_COUNTS:
            flow = stochastic_flow(robot, stochastic, samples)
            stats = time_calls(
                lambda i, f=flow: f.step(qs[i % n], vs[i % n]), max(calls // 10, 50), warmup=20
            )
            yield BenchRow(f"wasserstein_{stochastic}", "wasserstein", 5, *stats, samples=samples)
    for method in SUITE_METHODS:
        flow, sq, sv, count = suite_flow(method)
        m = len(sq)
        stats = time_calls(
            lambda i, f=flow, a=sq, b=sv, c=m: f.step(a[i % c], b[i % c]), max(calls // 10, 50), warmup=20
        )
        yield BenchRow(f"suite_{method}", "wasserstein", count, *stats, samples=flow.resolver.n_samples)
    yield posture_solve_row(max(calls // 100, 10))
    yield from self_collision_rows(robot, qs, vs, calls)


def posture_solve_row(calls: int) -> BenchRow:
    """``posture_solve``: one solve of the posture proposal's postures (its 32 IK starts) on trap 0."""
    from scenarios.build import build_flow
    from scenarios.suite import generate
    from scenarios.traps import with_method

    setup = build_flow(with_method(generate("traps", 1, 0)[0], SUITE_METHODS[-1]))
    leaf, home = setup.posture_leaf, setup.robot.home
    stats = time_calls(lambda i: leaf.solve(home), calls, warmup=2)
    return BenchRow("posture_solve", "-", len(setup.scenario.obstacles), *stats, samples=int(leaf.n_starts))


def batch_rows(robot, resolvers: Iterable[str], calls: int):
    """The ``batch`` rows: per-state times of :meth:`rmp.Flow.step_batch` against single steps."""
    qs, vs = states(robot, max(THREAD_BATCH_SIZES), seed=1)
    n = len(qs)
    for name in resolvers:
        flow = reach_flow(robot, RESOLVER_FACTORIES[name](), 5)
        single = time_calls(lambda i, f=flow: f.step(qs[i % n], vs[i % n]), calls)[0]
        for case, threads in (("batch", 1), ("batch_threads", None)):
            for size in BATCH_SIZES if threads == 1 else THREAD_BATCH_SIZES:
                Q, V = qs[:size], vs[:size]
                median, p90 = time_calls(
                    lambda i, f=flow, a=Q, b=V, t=threads: f.step_batch(a, b, threads=t),
                    max(calls // size, 20),
                    20,
                )
                per_state = median / size
                yield BenchRow(case, name, 5, per_state, p90 / size, batch=size, speedup=single / per_state)


SUITE_METHODS = (
    "wasserstein-sample",
    "wasserstein-sample-body",
    "wasserstein-sample-4way-body",
    "wasserstein-sample-4way-body-posture",
)


def suite_flow(method: str):
    """The flow of trap scenario 0 (seed 0, Panda) for ``method``, states where it is active, its obstacles.

    The states are those where a proposal leaf (the tool's or the body's detour, the postures) proposes (the
    tool driven toward the wall by the flow itself, from home); the home state when none ever does.
    """
    from scenarios.build import build_flow
    from scenarios.suite import generate
    from scenarios.traps import with_method

    setup = build_flow(with_method(generate("traps", 1, 0)[0], method))
    flow, robot = setup.flow, setup.robot
    q, v, qs, vs = robot.home.copy(), np.zeros(robot.nv), [], []
    for _ in range(4000):
        qdd = flow.step(q, v)
        proposals = [
            leaf
            for leaf in (setup.detour_leaf, setup.body_detour_leaf, setup.posture_leaf)
            if leaf is not None
        ]
        if any(leaf.last is not None and leaf.last.distribution is not None for leaf in proposals):
            qs.append(q.copy())
            vs.append(v.copy())
            if len(qs) == 64:
                break
        v = v + qdd * 1e-3
        q = q + v * 1e-3
    if not qs:
        qs, vs = [robot.home], [np.zeros(robot.nv)]
    return flow, np.array(qs), np.array(vs), len(setup.scenario.obstacles)


SELF_COLLISION_CASES = (
    "self_collision",
    "self_collision_near",
    "self_collision_coal",
    "self_collision_coal_near",
)


def self_collision_flow(robot, all_pairs: bool = False):
    """``reach`` plus self-collision avoidance (the culled map, or coal on every pair if ``all_pairs``)."""
    leaf = rmp.leaves.SelfCollisionAvoidance()
    if all_pairs:
        radius = leaf.metric_modulation_radius
        leaf = rmp.leaves.SelfCollisionAvoidance(
            task_map=rmp.maps.GeometryPairDistance(robot.collision_model, robot.self_collision_pairs, radius)
        )
    flow = reach_flow(robot, rmp.Deterministic(), None)
    flow.add(leaf)
    return flow


def near_states(robot, count: int = 64, seed: int = 0):
    """Seeded states within the joint limits where at least one link pair is within the leaf's radius."""
    rng = np.random.default_rng([seed, 0x5E1F])
    flow = self_collision_flow(robot)
    leaf = flow.leaves[-1]
    low, high = np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi)
    qs, vs = [], []
    while len(qs) < count:
        q, v = rng.uniform(low, high), rng.uniform(-0.5, 0.5, robot.nv)
        flow.step(q, v)
        if leaf.last.task.count:
            qs.append(q)
            vs.append(v)
    return np.array(qs), np.array(vs)


def self_collision_rows(robot, qs, vs, calls: int):
    """The :data:`SELF_COLLISION_CASES` rows (deterministic resolver): near home and near self-contact."""
    near_q, near_v = near_states(robot)
    for all_pairs, suffix in ((False, ""), (True, "_coal")):
        for states_q, states_v, where in ((qs, vs, ""), (near_q, near_v, "_near")):
            flow = self_collision_flow(robot, all_pairs)
            m = len(states_q)
            stats = time_calls(
                lambda i, f=flow, a=states_q, b=states_v, c=m: f.step(a[i % c], b[i % c]), calls
            )
            yield BenchRow(f"self_collision{suffix}{where}", "deterministic", 0, *stats)
