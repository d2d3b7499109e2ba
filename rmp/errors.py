"""Typed errors of the RMP core: every failure a user can cause has its own class."""

from __future__ import annotations

from collections.abc import Iterable


class RmpError(Exception):
    """Base class of every error raised by :mod:`rmp`."""


class FrameNotFound(RmpError, KeyError):
    """A frame name that the model does not have; the message lists the valid names."""

    def __init__(self, name: str, valid: Iterable[str]):
        self.name = name
        self.valid = sorted(valid)
        super().__init__(f"unknown frame {name!r}; valid frames: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class ShapeError(RmpError, ValueError):
    """An array whose shape is not the expected one; the message names both."""

    def __init__(self, what: str, expected: tuple | str, got: tuple):
        self.what, self.expected, self.got = what, expected, got
        super().__init__(f"{what}: expected shape {expected}, got {got}")


class NonFiniteError(RmpError, FloatingPointError):
    """A state, metric or command that contains NaN or infinity."""


class SingularError(RmpError, ArithmeticError):
    """A resolve whose metric cannot be inverted even after regularization."""


class InvalidGain(RmpError, ValueError):
    """A leaf or resolver parameter outside its allowed range."""


class InvalidNode(RmpError, TypeError):
    """A :class:`rmp.maps.Node` built on something that is not a task map, or from non-functions."""


class InfeasibleError(RmpError):
    """A constrained resolve whose QP has no solution."""


class GeometryFileError(RmpError, ValueError):
    """A mesh or point-cloud file that cannot be used: missing, empty, malformed, no faces, unknown format.

    Attributes:
        path: the file as given.
        reason: what is wrong with it.

    """

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{self.path}: {reason}")


class BatchError(RmpError, TypeError):
    """A flow that :meth:`rmp.Flow.step_batch` cannot batch; the message names what and lists what can."""
