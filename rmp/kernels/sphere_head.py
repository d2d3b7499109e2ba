"""The floats every collision entry of the compiled program starts with (:func:`rmp.fused_layout._collision`).

``(weight, cutoff [m], the barrier's 10 gains, radii (S,) [m], centre offsets (S, 3) [m], the primitives'
parameter rows (O, ROW), their velocities (O, 3) [m/s])``; read by ``COLLISION`` (:mod:`rmp.kernels.fused`)
and ``FIELD_COLLISION`` (:mod:`rmp.kernels.fields`) entries alike.
"""

from __future__ import annotations

from rmp.geometry.distance import PARAMS as ROW
from rmp.kernels.jit import inline


@inline
def sphere_head(F, fo, S, O):  # noqa: E741
    """``(cutoff, gains (10,), radii, offsets, params, velocities)`` of the entry at ``F[fo:]``."""
    r = fo + 12
    radii, offsets = F[r : r + S], F[r + S : r + 4 * S].reshape(S, 3)
    r += 4 * S
    params = F[r : r + ROW * O].reshape(O, ROW)
    velocities = F[r + ROW * O : r + (ROW + 3) * O].reshape(O, 3)
    return F[fo + 1], F[fo + 2 : fo + 12], radii, offsets, params, velocities
