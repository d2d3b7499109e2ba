"""Results as a table: one Parquet row per run, written so that a killed sweep loses no finished run.

The table ``results.parquet`` is one ordinary Parquet file (pandas and duckdb read it as it is). Next
to it, the folder ``results.parquet.parts/`` is the sweep's journal while it runs:

1. each finished run is written at once as a small Parquet *fragment* in the journal: written to a temporary
   file, ``fsync``'d, then renamed (atomic), so a fragment is either whole or absent, whatever kills the
   process (Ctrl-C, ``kill -9``, a power cut after the rename);
2. every few seconds, and when the sweep ends, the table and all fragments are *consolidated*: the union,
   one row per ``run_id``, is written to the table by the same atomic replace, and only then are the
   fragments it now holds deleted. Killed between the two steps, the next read sees some rows twice and
   keeps one.

So what a sweep has done is always the table plus the journal, read by :meth:`ResultStore.table`; a rerun
with the same ``--out`` skips every ``run_id`` found there. An exclusive lock on the journal folder stops a
second sweep from writing the same table at the same time (the lock dies with its process).
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

from scenarios.jobs import JOB_COLUMNS
from scenarios.metrics import METRIC_KEYS
from scenarios.output import write_bytes

#: Columns after the metrics.
TAIL_COLUMNS = ("error", "wall_s", "toml")
#: Columns whose values depend on the machine's speed (wall time, step timings), not on the run itself.
TIMING_COLUMNS = ("wall_s", "control_step_us_median", "control_step_us_p99", "real_time_factor")
#: Seconds between two consolidations while a sweep runs.
CONSOLIDATE_EVERY_S = 3.0


class ResultsError(OSError):
    """A results path that cannot be used (not a Parquet table, wrong columns, in use by another sweep)."""


def schema():
    """The Arrow schema of a results table."""
    import pyarrow as pa

    kinds = {
        "seed": pa.int64(),
        "index": pa.int64(),
        "success": pa.bool_(),
        "collisions": pa.int64(),
        "obstacle_strikes": pa.int64(),
        "joint_limit_violations": pa.int64(),
    }
    fields = [pa.field(name, kinds.get(name, pa.string())) for name in JOB_COLUMNS]
    fields += [pa.field(name, kinds.get(name, pa.float64())) for name in METRIC_KEYS]
    fields += [pa.field("error", pa.string()), pa.field("wall_s", pa.float64())]
    fields += [pa.field("toml", pa.string())]
    return pa.schema(fields)


def _to_table(rows: Sequence[dict]):
    import pyarrow as pa

    names = schema().names
    return pa.Table.from_pylist([{k: row.get(k) for k in names} for row in rows], schema=schema())


def _sort_key(row: dict):
    return tuple(row[k] for k in ("suite", "seed", "robot", "method", "index", "scenario", "run_id"))


class ResultStore:
    """The results table at ``path`` and its journal (see the module docstring).

    Raises:
        ResultsError: ``path`` is a folder, is not a Parquet file, has other columns, or another sweep holds
            its journal.

    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.parts = self.path.with_name(self.path.name + ".parts")
        if self.path.is_dir():
            raise ResultsError(f"{self.path}: is a folder; --out takes a .parquet file")
        if not self.path.parent.is_dir():
            raise ResultsError(f"{self.path}: folder {self.path.parent} does not exist")
        if self.path.exists():
            self._read(self.path)  # fails early on a file that is not ours
        self._lock = None
        self._last_consolidation = time.monotonic()
        self._counter = 0

    def _read(self, path: Path):
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(path)
        except pa.ArrowCancelled:  # Arrow's own name for a Ctrl-C during the read
            raise KeyboardInterrupt from None
        except (OSError, pa.ArrowException) as error:
            raise ResultsError(f"{path}: not a readable Parquet file ({error})") from None
        if table.schema.names != schema().names:
            missing = sorted(set(schema().names) - set(table.schema.names))
            raise ResultsError(
                f"{path}: not a results table of this version (columns missing: {', '.join(missing) or '-'}; "
                f"expected: {', '.join(schema().names)})"
            )
        return table.cast(schema())

    def open(self) -> ResultStore:
        """Take the journal's lock (creating the folder) and drop temporary files a killed sweep left."""
        import fcntl

        self.parts.mkdir(exist_ok=True)
        handle = open(self.parts / ".lock", "w")  # noqa: SIM115 - held for the store's life
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise ResultsError(f"{self.path}: another sweep is writing this table") from None
        self._lock = handle
        for stale in self.parts.glob(".*.tmp"):
            stale.unlink()
        return self

    def close(self) -> None:
        """Consolidate, remove the empty journal and release the lock."""
        if self._lock is None:
            return
        self.consolidate()
        (self.parts / ".lock").unlink(missing_ok=True)
        try:
            self.parts.rmdir()
        except OSError:
            pass  # fragments remain (a failed consolidation): they are read next time
        self._lock.close()
        self._lock = None

    def __enter__(self) -> ResultStore:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def _fragments(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []

    def rows(self, run_ids: Iterable[str] | None = None) -> list[dict]:
        """Every row of the table and journal, one per ``run_id``, in table order.

        With ``run_ids``, only those rows, in that order.
        """
        found: dict[str, dict] = {}
        sources = ([self.path] if self.path.exists() else []) + self._fragments()
        for source in sources:
            for row in self._read(source).to_pylist():
                found.setdefault(row["run_id"], row)
        if run_ids is None:
            return sorted(found.values(), key=_sort_key)
        return [found[i] for i in run_ids if i in found]

    def done(self) -> set[str]:
        """The ``run_id`` of every run already in the table or its journal."""
        return {row["run_id"] for row in self.rows()}

    def append(self, rows: Sequence[dict]) -> None:
        """Write ``rows`` as one fragment of the journal (atomically); consolidate if it is time."""
        import pyarrow.parquet as pq

        if not rows:
            return
        buffer = io.BytesIO()
        pq.write_table(_to_table(rows), buffer)
        self._counter += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._counter:06d}.parquet"
        write_bytes(self.parts / name, buffer.getvalue())
        if time.monotonic() - self._last_consolidation >= CONSOLIDATE_EVERY_S:
            self.consolidate()

    def consolidate(self) -> None:
        """Rewrite the table with every row of the journal, then delete those fragments."""
        import pyarrow.parquet as pq

        fragments = self._fragments()
        self._last_consolidation = time.monotonic()
        if not fragments:
            return
        rows = self.rows()
        buffer = io.BytesIO()
        pq.write_table(_to_table(rows), buffer)
        write_bytes(self.path, buffer.getvalue())
        for fragment in fragments:
            fragment.unlink()
