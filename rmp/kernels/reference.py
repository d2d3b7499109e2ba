r"""The arithmetic of one :class:`rmp.Controller` tick, compiled (the controller's docstring has the maths).

Each function does, element by element and in the same order, what the controller's numpy expressions
did, so the reference and the commands are the same bit for bit:

- :func:`integrate`: ``v_r <- v_r + h a_r``, ``q_r <- q_r + h v_r``;
- :func:`remember`: store ``(now, q_r, v_r)`` in row ``count % R`` of the ring of the last ``max_age_s``;
- :func:`past_row`: the row of the stored reference at the latest tick not after ``t``;
- :func:`blend`: ``x_r <- x_r + beta (x_m - x_then)`` for ``x = q, v``, and the same shift of the stored
  rows (so that no innovation is counted twice);
- :func:`command`: ``v = v_r + dt a``, ``q = q_r + dt v``, clipped like ``np.minimum(np.maximum(.))``;
- :func:`advance`: the first four in one call, for the usual tick (a fresh sample of a synced reference).
"""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import njit


@njit
def integrate(q, v, a, h):
    """``v += h a``, then ``q += h v`` (semi-implicit Euler over ``h`` [s])."""
    for i in range(v.shape[0]):
        v[i] += h * a[i]
    for i in range(q.shape[0]):
        q[i] += h * v[i]


@njit
def remember(now, q, v, past_t, past_q, past_v, count, ordered):
    """Store ``(now, q, v)`` at row ``count % R``; return ``(count + 1, ordered)``.

    ``ordered`` (0 or 1) turns 0 when ``now`` is earlier than the previous row's time (a clock that went
    back) and 1 again at ``count = 0``.
    """
    size = past_t.shape[0]
    row = count % size
    if count == 0:
        ordered = 1
    elif now < past_t[(count - 1) % size]:
        ordered = 0
    past_t[row] = now
    past_q[row] = q
    past_v[row] = v
    return count + 1, ordered


@njit
def past_row(past_t, count, ordered, limit):
    """Row of the reference stored at the latest time ``<= limit`` (the lowest of equal rows), or -1.

    While the rows are in time order the walk goes back from the newest row; otherwise every row is
    searched (the first row of the largest eligible time, as ``np.argmax``).
    """
    size = past_t.shape[0]
    stored = min(count, size)
    if not ordered:
        best = -1
        for i in range(stored):
            if past_t[i] <= limit and (best < 0 or past_t[i] > past_t[best]):
                best = i
        return best
    newest = (count - 1) % size
    for back in range(stored):
        row = (newest - back) % size
        when = past_t[row]
        if when <= limit:
            best = row
            for older in range(back + 1, stored):  # the same time stored more than once
                other = (newest - older) % size
                if past_t[other] != when:
                    break
                best = min(best, other)
            return best
    return -1


@njit
def blend(q, v, q_m, v_m, row, beta, past_q, past_v, count):
    """Move ``q, v`` and the stored rows by ``beta`` of the gap to the measurement (row -1: the current)."""
    nq, nv = q.shape[0], v.shape[0]
    dq, dv = np.empty(nq), np.empty(nv)
    for i in range(nq):
        dq[i] = beta * (q_m[i] - (q[i] if row < 0 else past_q[row, i]))
    for i in range(nv):
        dv[i] = beta * (v_m[i] - (v[i] if row < 0 else past_v[row, i]))
    for i in range(nq):
        q[i] += dq[i]
    for i in range(nv):
        v[i] += dv[i]
    rows = min(count, past_q.shape[0])
    for r in range(rows):
        for i in range(nq):
            past_q[r, i] += dq[i]
        for i in range(nv):
            past_v[r, i] += dv[i]


@njit
def command(q, v, a, dt, q_min, q_max, v_low, v_max):
    """``(a, a, q target, v target)``: two copies of ``a``, ``v = v + dt a``, ``q = q + dt v``, clipped."""
    nq, nv = q.shape[0], v.shape[0]
    acc, out, q_next, v_next = np.empty(nv), np.empty(nv), np.empty(nq), np.empty(nv)
    for i in range(nv):
        acc[i] = out[i] = a[i]
        v_next[i] = v[i] + dt * a[i]
    for i in range(nq):
        x = q[i] + dt * v_next[i]
        x = x if (x >= q_min[i] or x != x) else q_min[i]
        q_next[i] = x if (x <= q_max[i] or x != x) else q_max[i]
    for i in range(nv):
        x = v_next[i]
        x = x if (x >= v_low[i] or x != x) else v_low[i]
        v_next[i] = x if (x <= v_max[i] or x != x) else v_max[i]
    return acc, out, q_next, v_next


@njit
def advance(now, h, q, v, a, past_t, past_q, past_v, count, ordered, q_m, v_m, limit, beta):
    """A tick on a fresh sample in one call: :func:`integrate`, :func:`remember`, :func:`blend`.

    Integrates over ``h`` [s], stores the reference at ``now``, then (if ``beta > 0``) blends toward
    ``(q_m, v_m)`` from the row :func:`past_row` finds for ``limit``.

    Returns:
        ``(count, ordered)`` as :func:`remember`.

    """
    integrate(q, v, a, h)
    count, ordered = remember(now, q, v, past_t, past_q, past_v, count, ordered)
    if beta > 0.0:
        row = past_row(past_t, count, ordered, limit)
        blend(q, v, q_m, v_m, row, beta, past_q, past_v, count)
    return count, ordered
