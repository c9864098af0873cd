"""PSSM split positions: the formulas of split_schemes.py (Zhang et al. 2006) and their properties."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hybrid.techniques.shadow_maps.split_schemes import split_positions

ranges = st.tuples(st.floats(1e-6, 1e3), st.floats(1.0001, 1e6)).map(lambda t: (t[0], t[0] * t[1]))
schemes = st.sampled_from(["uniform", "log", "practical"])


def test_positions_follow_the_formulas():
    n, f, m = 0.1, 500.0, 4
    i = np.arange(m + 1)
    uni = n + (f - n) * i / m
    log = n * (f / n) ** (i / m)
    np.testing.assert_allclose(split_positions(n, f, m, "uniform"), uni, rtol=1e-12)
    np.testing.assert_allclose(split_positions(n, f, m, "log"), log, rtol=1e-12)
    np.testing.assert_allclose(split_positions(n, f, m, "practical", 0.3), 0.3 * log + 0.7 * uni, rtol=1e-12)


@given(ranges, st.integers(1, 8), schemes, st.floats(0, 1))
def test_positions_are_monotone_finite_and_exact_at_the_ends(nf, m, scheme, lam):
    near, far = nf
    c = split_positions(near, far, m, scheme, lam)
    assert len(c) == m + 1 and np.all(np.isfinite(c))
    assert c[0] == near and c[-1] == far
    assert np.all(np.diff(c) >= 0)


@given(ranges, st.integers(1, 8))
def test_lambda_zero_and_one_give_the_pure_schemes(nf, m):
    near, far = nf
    np.testing.assert_allclose(split_positions(near, far, m, "practical", 0.0), split_positions(near, far, m, "uniform"), rtol=1e-12)
    np.testing.assert_allclose(split_positions(near, far, m, "practical", 1.0), split_positions(near, far, m, "log"), rtol=1e-12)


def test_tiny_near_over_far_stays_finite():
    c = split_positions(1e-6, 1.0, 8, "log")
    assert np.all(np.isfinite(c)) and np.all(np.diff(c) > 0)


@pytest.mark.parametrize("args", [(0.0, 1.0, 4), (1.0, 1.0, 4), (1.0, 2.0, 0), (1.0, np.inf, 2)])
def test_invalid_ranges_are_rejected(args):
    with pytest.raises(ValueError):
        split_positions(*args)


def test_unknown_scheme_and_lambda_out_of_range_are_rejected():
    with pytest.raises(ValueError, match="scheme"):
        split_positions(0.1, 1.0, 2, "cubic")
    with pytest.raises(ValueError, match="lambda"):
        split_positions(0.1, 1.0, 2, "practical", 1.5)
