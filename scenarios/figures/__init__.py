"""The paper's figures, reproduced by ``rmp figure NAME``.

Each figure is one module with ``compute(resolution=None, seeds=None) -> dict`` (the data behind the plot,
JSON-serializable) and ``plot(data, path)`` (writes the image with matplotlib's Agg backend). ``resolution``
and ``seeds`` shrink the computation for tests; ``None`` means the published settings.

Layer: may import ``rmp`` (only :mod:`rmp.centroids`); nothing else of the project, not even the rest of
``scenarios``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: Figure name -> module under :mod:`scenarios.figures`.
FIGURES = {
    "attractor-3state": "attractor_3state",
    "attractor-pacboy": "attractor_pacboy",
    "tyranny": "tyranny",
    "mmd": "mmd_errors",
}


class UnknownFigureError(KeyError):
    """A figure name that does not exist; the message lists the valid names."""

    def __init__(self, name: str):
        self.name = name
        super().__init__(f"unknown figure {name!r}; valid figures: {', '.join(FIGURES)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


def load(name: str) -> ModuleType:
    """Import the module of the figure called ``name``.

    Raises:
        UnknownFigureError: ``name`` is not one of :data:`FIGURES`.

    """
    if name not in FIGURES:
        raise UnknownFigureError(name)
    return importlib.import_module(f"scenarios.figures.{FIGURES[name]}")
