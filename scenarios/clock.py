"""Wall-clock cost of the repeated calls of a control loop."""

from __future__ import annotations

import time


class StepTimer:
    """Wall-clock cost of a repeated call (e.g. the controller's ``flow.step``), in microseconds.

    >>> timer = StepTimer()
    >>> with timer:
    ...     pass
    >>> timer.count
    1
    """

    def __init__(self):
        self.count = 0
        self.total_us = 0.0
        self.max_us = 0.0
        self._start = 0

    def __enter__(self) -> StepTimer:
        self._start = time.perf_counter_ns()
        return self

    def __exit__(self, *exc) -> None:
        elapsed = (time.perf_counter_ns() - self._start) * 1e-3
        self.count += 1
        self.total_us += elapsed
        self.max_us = max(self.max_us, elapsed)

    @property
    def mean_us(self) -> float:
        """Mean cost of a call [us] (0 before the first)."""
        return self.total_us / self.count if self.count else 0.0

    def __repr__(self) -> str:
        return f"StepTimer(count={self.count}, mean_us={self.mean_us:.1f}, max_us={self.max_us:.1f})"
