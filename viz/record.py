"""``HtmlRecorder``: record a run as a meshcat animation in one self-contained HTML file.

The page inlines meshcat's viewer script, the robot's meshes and every keyframe, so it opens offline in any
browser with WebGL (the "Open Controls" panel plays, pauses and scrubs the animation). No server or port is
used: the scene is built in-process (:class:`viz.offline.OfflineWindow`). The tool's trace appears piece by
piece as the replay reaches it. The page opens with the camera framed on the whole run (every obstacle and
target, the arm along its path and the trace, from the side that hides the least of the arm).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from viz.errors import VizUnavailable
from viz.observer import SceneObserver

TRACE_CHUNK_FRAMES = 10


class HtmlRecorder(SceneObserver):
    """A run observer that writes the whole run to ``path`` when it is closed.

    The file is written atomically in :meth:`close` (a temporary file in the same folder, then
    ``os.replace``), so a reader never sees half a page. A run that fails midway still writes what was
    recorded up to then.

    Args:
        path: output HTML file.
        rate_hz: keyframe rate [Hz of simulated time].
        show_spheres: whether the control spheres are visible in the replay.

    Raises:
        VizUnavailable: if meshcat is not installed.

    """

    def __init__(self, path: str | os.PathLike, *, rate_hz: float = 30.0, show_spheres: bool = True):
        try:
            import meshcat  # noqa: F401
        except ImportError as error:
            raise VizUnavailable("recording needs meshcat: pip install 'rmp-centroids[viz]'") from error
        super().__init__(rate_hz, show_spheres)
        self.path = Path(path)
        self.window = None
        self.frames = 0
        self.bytes_written = 0
        self._closed = False

    def _open(self):
        """Return a visualizer on a new in-process window."""
        import meshcat

        from viz.offline import OfflineWindow

        self.window = OfflineWindow()
        return meshcat.Visualizer(window=self.window)

    def _sink(self, vis):
        from viz.sinks import AnimationSink

        return AnimationSink(vis, self.clock.rate_hz)

    def _show(self, frame: int, t: float, draw) -> None:
        """Keyframe the state at display frame ``frame``."""
        self.sink.frame = frame
        draw()
        self.scene.trace_frames.append(frame)
        self.frames += 1

    def _draw_trace(self) -> None:
        trace, frames = self.scene.trace, self.scene.trace_frames
        for j, start in enumerate(range(0, len(trace) - 1, TRACE_CHUNK_FRAMES)):
            path = f"rmp/trace/{j}"
            self.scene.draw_trace(path, np.array(trace[start : start + TRACE_CHUNK_FRAMES + 1]))
            first, shown = frames[0], frames[min(start + TRACE_CHUNK_FRAMES, len(frames) - 1)]
            if shown > first:
                self.sink.frame = first
                self.sink.visible(path, False)
            self.sink.frame = shown
            self.sink.visible(path, True)

    def html(self) -> str:
        """Return the recording so far as an HTML page."""
        return self.window.html(title=f"rmp: {self.scene.robot.name}")

    def close(self) -> None:
        """Write the file (once); nothing is written if :meth:`start` was never called."""
        if self._closed or self.scene is None:
            self._closed = True
            return
        self._closed = True
        self.scene.frame_run()
        self._draw_trace()
        self.scene.vis.set_animation(self.sink.animation, play=True, repetitions=1)
        text = self.html().encode("utf-8")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle, temp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(text)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temp, 0o666 & ~umask)
            os.replace(temp, self.path)
        except BaseException:
            Path(temp).unlink(missing_ok=True)
            raise
        self.bytes_written = len(text)
