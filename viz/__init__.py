"""Visualization of runs: a live meshcat viewer, a self-contained HTML recorder, offscreen snapshots.

>>> from viz.live import LiveViewer          # rmp run SCENARIO --viz [--speed X]
>>> from viz.record import HtmlRecorder      # rmp run SCENARIO --record FILE.html
>>> from viz.snapshot import render_png      # rmp run SCENARIO --snapshot FILE.png --at T --ghosts N
>>> from viz.framing import frame_robot      # the camera both use: everything in view, the arm in sight

Only :mod:`viz.errors` is imported here, so ``from viz import VizUnavailable`` works without meshcat (the
``viz`` extra: ``pip install 'rmp-centroids[viz]'``).

Layer: may import ``rmp`` and ``robots``; nothing of ``scenarios`` (a run is drawn from what the runner
hands over: the robot, its obstacles, states and traces).
"""

from viz.errors import VizUnavailable

__all__ = ["VizUnavailable"]
