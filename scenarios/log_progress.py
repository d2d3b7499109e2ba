"""Progress that suits both a terminal and a log file.

On a terminal (``stderr.isatty()``) :func:`progress_bar` is a tqdm bar. In a pipe or a file it writes at most
one plain line per :data:`LOG_PERIOD_S` (``scenarios 120/1000 (12%) 31 s``) and one at the end, so a log of a
long suite stays readable.
"""

from __future__ import annotations

import sys
import time

LOG_PERIOD_S = 10.0


class LogProgress:
    """A progress counter that prints a line to ``stream`` at most every ``period_s`` [s], and at the end."""

    def __init__(
        self, total: int, desc: str, stream=None, period_s: float = LOG_PERIOD_S, clock=time.monotonic
    ):
        self.total, self.desc, self.period_s = int(total), desc, float(period_s)
        self.stream = sys.stderr if stream is None else stream
        self.count = 0
        self._clock = clock
        self._start = clock()
        self._last = self._start
        self._closed = False

    def _line(self) -> None:
        share = self.count / self.total if self.total else 1.0
        elapsed = self._clock() - self._start
        print(
            f"{self.desc} {self.count}/{self.total} ({share:.0%}) {elapsed:.0f} s",
            file=self.stream,
            flush=True,
        )

    def update(self, n: int = 1) -> None:
        """Count ``n`` more done; print a line if the last one is ``period_s`` old."""
        self.count += n
        now = self._clock()
        if now - self._last >= self.period_s:
            self._last = now
            self._line()

    def close(self) -> None:
        """Print the final line (once)."""
        if not self._closed:
            self._closed = True
            self._line()


class _Silent:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total: int, desc: str, *, enabled: bool = True, stream=None, initial: int = 0):
    """A tqdm bar on a terminal, a :class:`LogProgress` elsewhere, nothing when not ``enabled``.

    ``initial`` runs count as done from the start (a resumed sweep).
    """
    stream = sys.stderr if stream is None else stream
    if not enabled:
        return _Silent()
    if getattr(stream, "isatty", lambda: False)():
        from tqdm import tqdm

        return tqdm(total=total, initial=initial, file=stream, desc=desc, unit="run")
    bar = LogProgress(total, desc, stream)
    bar.count = int(initial)
    return bar
