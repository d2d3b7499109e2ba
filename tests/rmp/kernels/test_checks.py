"""The compiled finiteness tests agree with numpy on arrays of any shape, contiguous or not."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rmp.kernels.checks import finite, finite2


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.lists(st.integers(0, 4), min_size=1, max_size=3),
    bad=st.sampled_from([None, np.nan, np.inf, -np.inf]),
    transpose=st.booleans(),
)
def test_finite_matches_numpy(seed, shape, bad, transpose):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=shape)
    if bad is not None and a.size:
        a.flat[rng.integers(a.size)] = bad
    if transpose:
        a = a.T
    expected = bool(np.isfinite(a).all())
    assert finite(a) == expected
    assert finite2(a, np.ones(3)) == expected
    assert finite2(np.ones((2, 2)), a) == expected
