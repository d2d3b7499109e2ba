"""Finiteness tests of small arrays of any shape, without numpy's temporary boolean arrays."""

from __future__ import annotations

import math

from rmp.kernels.jit import njit


@njit
def finite(a):
    """Whether every entry of ``a`` is finite."""
    for x in a.flat:
        if not math.isfinite(x):
            return False
    return True


@njit
def finite2(a, b):
    """Whether every entry of ``a`` and of ``b`` is finite."""
    return finite(a) and finite(b)
