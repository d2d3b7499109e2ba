"""Progress for logs: a bar on a terminal, at most one line per 10 s in a pipe."""

from __future__ import annotations

import io

from scenarios.log_progress import LOG_PERIOD_S, LogProgress, progress_bar


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_pipe_gets_at_most_one_line_per_period():
    stream, clock = io.StringIO(), FakeClock()
    bar = LogProgress(1000, "scenarios", stream, clock=clock)
    for _ in range(1000):
        clock.now += 0.1  # 100 s in all
        bar.update()
    bar.close()
    bar.close()  # once
    lines = stream.getvalue().splitlines()
    assert len(lines) <= 100 / LOG_PERIOD_S + 1
    assert len(lines) >= 100 / LOG_PERIOD_S - 1
    assert lines[-1] == "scenarios 1000/1000 (100%) 100 s"
    assert "\r" not in stream.getvalue()


def test_progress_bar_picks_by_stream():
    assert isinstance(progress_bar(3, "x", stream=io.StringIO()), LogProgress)
    assert not isinstance(progress_bar(3, "x", stream=Terminal()), LogProgress)  # tqdm on a terminal
    stream = io.StringIO()
    silent = progress_bar(3, "x", enabled=False, stream=stream)
    silent.update()
    silent.close()
    assert stream.getvalue() == ""
