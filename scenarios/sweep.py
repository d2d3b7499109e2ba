"""Running a list of jobs on an executor, recording each row as it arrives, skipping what is already done."""

from __future__ import annotations

from collections.abc import Sequence

from scenarios.jobs import Job, run_job, unique


def sweep(
    jobs: Sequence[Job], executor, store=None, *, progress: bool = True, function=run_job
) -> tuple[list[dict], int]:
    """Run the ``jobs`` that ``store`` does not have yet on ``executor``; return ``(rows, ran)``.

    Each row goes to ``store`` (a :class:`scenarios.results.ResultStore`, opened) the moment it arrives, and
    the progress (stderr: a bar on a terminal, a line per 10 s in a log) counts it then. ``rows`` are those
    of ``jobs``, in their order, read back from the store (or as they came, without one); ``ran`` is how
    many ran now. On Ctrl-C the rows that arrived
    are kept and ``KeyboardInterrupt`` propagates. A job given twice (same ``run_id``) runs once.
    """
    from scenarios.log_progress import progress_bar

    wanted = [job.run_id for job in jobs]  # a job given twice runs once; both get its row
    jobs = unique(jobs)
    done = store.done() if store is not None else set()
    todo = [job for job in jobs if job.run_id not in done]
    bar = progress_bar(len(jobs), "scenarios", enabled=progress, initial=len(jobs) - len(todo))
    arrived: dict[str, dict] = {}
    results = executor.map(function, todo)
    try:
        for _, row in results:
            if store is not None:
                store.append([row])
            arrived[row["run_id"]] = row
            bar.update()
    finally:
        results.close()  # stops the pool or cancels the tasks now, not whenever the generator is collected
        bar.close()
        if store is not None:
            store.consolidate()
    if store is not None:
        return store.rows(wanted), len(arrived)
    return [arrived[i] for i in wanted if i in arrived], len(arrived)
