"""Where the runs of a sweep execute: a process pool on this machine, or tasks on a Ray cluster.

An executor's :meth:`map` takes a picklable ``function`` and a list of jobs and yields ``(index, result)``
pairs *as they finish* (any order), so that the caller can record each result at once. Each job runs in a
fresh state (:func:`scenarios.runner.run_scenario` seeds everything from the scenario), so the same job gives
the same result on any executor, apart from timings.

- :class:`LocalExecutor` (``--executor local``): a ``multiprocessing`` pool of ``workers`` processes
  (default: all cores); one worker runs in this process.
- :class:`RayExecutor` (``--executor ray [--address ADDR]``): one Ray task per job, submitted at once and
  collected with ``ray.wait`` as they finish. A task whose worker process dies is retried (``max_retries``).
  Without ``address`` a private single-machine cluster is started on the loopback interface (no dashboard, a
  small object store) and shut down by :meth:`close`; with one, the cluster there is joined.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence

#: Executor names for ``--executor``.
EXECUTORS = ("local", "ray")
#: How to get Ray.
RAY_INSTALL = 'pip install -e ".[ray]"  (or: pip install "ray==2.61.0")'


class ExecutorUnavailable(RuntimeError):
    """An executor that cannot run here (Ray not installed, no cluster at the address)."""


def _init_worker(robot=None) -> None:
    """Load the suite's robot once per worker (a name, a URDF path or a ``[robot]`` table)."""
    import warnings

    warnings.filterwarnings("ignore", message="no control spheres")
    warnings.filterwarnings("ignore", message=".*no acceleration limits")
    if robot is not None:
        from scenarios.robot_source import load_robot

        load_robot(robot)


def _robot_of(job):
    scenario = getattr(job, "scenario", None)
    return getattr(scenario, "robot", None)


def _init_pool_worker(robot=None) -> None:
    """Set up a pool worker: one BLAS thread, Ctrl-C ignored.

    Each worker is one of ``workers`` processes sharing the cores, and its matrices are small: BLAS threads
    would only oversubscribe the cores (Ray's workers run with one thread for the same reason). Ctrl-C is
    the parent's to handle: it stops the pool, so that no run is cut short into a row.
    """
    import signal

    from threadpoolctl import threadpool_limits

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(1)
    _init_worker(robot)


def _indexed(item):
    function, index, job = item
    return index, function(job)


class LocalExecutor:
    """A process pool on this machine (see the module docstring)."""

    name = "local"

    def __init__(self, workers: int | None = None):
        self.workers = workers

    def map(self, function: Callable, jobs: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(index, function(jobs[index]))`` as each finishes."""
        if not jobs:
            return
        workers = max(1, min(self.workers or os.cpu_count() or 1, len(jobs)))
        robot = _robot_of(jobs[0])
        if workers == 1:
            _init_worker(robot)
            for index, job in enumerate(jobs):
                yield index, function(job)
            return
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        context = multiprocessing.get_context(method)
        with context.Pool(workers, initializer=_init_pool_worker, initargs=(robot,)) as pool:
            items = [(function, i, job) for i, job in enumerate(jobs)]
            yield from pool.imap_unordered(_indexed, items)

    def close(self) -> None:
        """Nothing to release (each :meth:`map` has its own pool)."""


def _ray():
    try:
        import ray
    except ImportError:
        raise ExecutorUnavailable(f"--executor ray needs Ray, not installed here: {RAY_INSTALL}") from None
    return ray


def start_local_ray(num_cpus: int, object_store_mb: int = 128, **options) -> None:
    """Start a private Ray cluster on this machine, on the loopback interface only.

    On Linux Ray names its node by the address of the interface that has the default route and its servers
    and workers talk to each other there. A private cluster has no use for another machine, so it is kept on
    ``127.0.0.1``: Ray does that on the platforms it treats as single-machine, and its switch for that
    (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``) is set here for this process and the helper processes Ray
    starts, which read it from the environment. No dashboard; ``options`` go to ``ray.init``.
    """
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    ray = _ray()
    from ray._private import ray_constants

    ray_constants.ENABLE_RAY_CLUSTER = False  # read when this process looks up its own node address
    ray.init(
        num_cpus=num_cpus,
        object_store_memory=object_store_mb * 1024 * 1024,
        _node_ip_address="127.0.0.1",
        include_dashboard=False,
        **options,
    )


def _call(function, job):
    _init_worker(_robot_of(job))
    return function(job)


class RayExecutor:
    """Ray tasks (see the module docstring).

    Args:
        address: a running cluster's address (``ray start --head`` prints it, e.g. ``"127.0.0.1:6379"``, or
            ``"auto"``); ``None`` starts a private local cluster.
        workers: CPUs of the private cluster (default: all cores).
        max_retries: times a task is run again after its worker process died.
        object_store_mb: object store size of the private cluster [MiB].

    Raises:
        ExecutorUnavailable: Ray is not installed, or no cluster answers at ``address``.

    """

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        max_retries: int = 3,
        object_store_mb: int = 128,
    ):
        ray = _ray()
        self._owner = False
        if not ray.is_initialized():
            options = {"log_to_driver": False, "logging_level": "warning"}
            try:
                if address is None:
                    start_local_ray(workers or os.cpu_count() or 1, object_store_mb, **options)
                else:
                    ray.init(address=address, include_dashboard=False, **options)
            except (ConnectionError, RuntimeError, ValueError) as error:
                raise ExecutorUnavailable(f"--executor ray: cannot reach a Ray cluster ({error})") from None
            self._owner = True
        self._task = ray.remote(max_retries=max_retries)(_call)

    def map(self, function: Callable, jobs: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(index, function(jobs[index]))`` as each task finishes."""
        ray = _ray()
        shared = ray.put(function)
        pending = {self._task.remote(shared, job): i for i, job in enumerate(jobs)}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    yield pending.pop(ref), ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        """Shut the private cluster down (a joined cluster is left running)."""
        if self._owner:
            _ray().shutdown()
            self._owner = False


def make_executor(name: str, *, workers: int | None = None, address: str | None = None):
    """The executor called ``name`` (:data:`EXECUTORS`).

    Raises:
        ExecutorUnavailable: ``name`` is unknown, or its executor cannot run here.

    """
    if name == "local":
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address=address, workers=workers)
    raise ExecutorUnavailable(f"unknown executor {name!r}; valid: {', '.join(EXECUTORS)}")
