"""Properties of the replicate machinery every sampled truth shares (reference.replicates), for any input."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numba import njit

from reference.replicates import PILOT_SEED, REPLICATES, estimate_stream, lattice_generator, per_replicate_counts, pilot_stream, point_set, rays_needed, row_shifts, stream_key, summarise, turn

# A replicate's fraction is 1 - (sum of weights) / count: never subnormal (near 1 floats are 1e-16 apart).
FRACTIONS = arrays(np.float64, st.tuples(st.integers(1, 20), st.just(REPLICATES)), elements=st.floats(0.0, 1.0, allow_subnormal=False))


@settings(max_examples=200, deadline=None)
@given(FRACTIONS, st.sampled_from([1, 2, 4, 16]), st.floats(1e-4, 0.5))
def test_the_rays_a_pilot_asks_for_are_finite_and_positive_whatever_it_saw(fractions, per_replicate, tolerance):
    mean, _, spread, n = summarise(fractions, np.full(len(fractions), per_replicate))
    rays = rays_needed(mean, spread, n, tolerance)
    assert np.all(np.isfinite(rays)) and np.all(rays >= 0)
    # A ray's variance is the replicates' variance times the rays of one replicate.
    disagreeing = ~((fractions == 0).all(axis=1) | (fractions == 1).all(axis=1))
    np.testing.assert_allclose(rays[disagreeing], fractions.var(axis=1, ddof=1)[disagreeing] * per_replicate / tolerance**2, rtol=1e-9, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.integers(1, 30), elements=st.floats(0.0, 1e9)), st.sampled_from([16, 32, 48, 64]), st.sampled_from([64, 256, 1000, 2048]))
def test_counts_are_powers_of_two_per_replicate_within_the_bounds(rays, min_samples, max_samples):
    counts = per_replicate_counts(rays, min(min_samples, max_samples), max_samples)
    assert np.all(counts >= 1) and np.all(counts & (counts - 1) == 0)  # powers of two: each replicate a Sobol' net
    assert np.all(counts * REPLICATES <= max(max_samples, REPLICATES))


@settings(max_examples=200, deadline=None)
@given(FRACTIONS, st.sampled_from([1, 2, 8, 64]))
def test_an_estimate_is_the_replicates_mean_with_a_finite_nonnegative_error_bar(fractions, per_replicate):
    counts = np.full(len(fractions), per_replicate)
    mean, stderr, spread, rays = summarise(fractions, counts)
    np.testing.assert_allclose(mean, fractions.mean(axis=1))
    assert np.all(np.isfinite(stderr)) and np.all(stderr >= 0) and np.all(spread >= 0)
    agreeing = (fractions == 0).all(axis=1) | (fractions == 1).all(axis=1)
    assert np.all(stderr[agreeing] > 0)  # all rays agreeing is no certainty: the Laplace bound
    np.testing.assert_array_equal(rays, counts * REPLICATES)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 2**40), min_size=1, max_size=50, unique=True), st.integers(0, 2**64 - 1), st.integers(1, 20))
def test_a_rows_shifts_are_a_unit_interval_shift_and_a_unit_turn_and_depend_on_the_row_and_key_alone(points, key, replicates):
    points = np.array(points, dtype=np.int64)
    together = np.empty((3, replicates, len(points)), np.float32)
    row_shifts(points, np.uint64(key), together)
    u, cos, sin = together.astype(np.float64)
    assert np.all((u >= 0.0) & (u < 1.0))
    np.testing.assert_allclose(cos**2 + sin**2, 1.0, atol=3e-7)
    alone = np.empty((3, replicates, 1), np.float32)
    row_shifts(points[-1:], np.uint64(key), alone)  # a chunk of one point draws its own rows' shifts
    np.testing.assert_array_equal(alone[:, :, 0], together[:, :, -1])


def test_turn_is_the_cosine_and_sine_of_every_24_bit_turn_to_an_ulp():
    """Against float64 cos and sin of 2 pi m / 2^24, over every m: within 1.2e-7 (an ulp of float32 at 1)."""
    m = np.arange(2**24)
    cos, sin = _turns(m)
    angle = 2.0 * np.pi * m / 2**24
    assert np.abs(cos - np.cos(angle)).max() < 1.2e-7
    assert np.abs(sin - np.sin(angle)).max() < 1.2e-7


@njit
def _turns(m):
    out = np.empty((2, len(m)), np.float32)
    for i in range(len(m)):
        out[0, i], out[1, i] = turn(m[i])
    return out


def test_row_shifts_are_uniform_and_their_two_dimensions_independent():
    """Against the uniform distribution over 2^20 rows: the shift's and the turn's means, variances and their correlation."""
    from scipy.stats import kstest

    shifts = np.empty((3, REPLICATES, 2**16), np.float32)
    row_shifts(np.arange(2**16), stream_key(np.random.SeedSequence(3)), shifts)
    u, cos, sin = shifts.reshape(3, -1).astype(np.float64)
    v = np.arctan2(sin, cos) / (2.0 * np.pi) % 1.0  # the turn, as a fraction of a whole one
    for x in (u, v):
        assert kstest(x, "uniform").pvalue > 1e-3
    assert abs(np.corrcoef(u, v)[0, 1]) < 5 / np.sqrt(u.size)  # five standard errors of a correlation of independent draws
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 5 / np.sqrt(u.size)  # consecutive rows too


@settings(max_examples=100, deadline=None)
@given(st.one_of(st.just(PILOT_SEED), st.integers(0, 2**128 - 1)))
def test_no_seed_draws_an_estimate_from_the_pilots_stream_and_every_seed_shares_the_pilots(seed):
    """The pilot's stream and its children (point set, shifts) are no estimate's, whatever the seed, the pilot's own included."""
    pilot, estimate = pilot_stream(), estimate_stream(seed)
    assert np.array_equal(pilot.generate_state(4), pilot_stream().generate_state(4))
    pilots = [pilot, *pilot.spawn(2)]
    for stream in (estimate, *estimate.spawn(2)):
        assert not any(np.array_equal(stream.generate_state(4), other.generate_state(4)) for other in pilots)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 20000), st.integers(0, 2**32 - 1))
def test_a_lattice_is_a_latin_set_whose_generator_is_coprime_and_the_same_for_every_seed(count, seed):
    """Both coordinates of the rank-1 lattice of any size are the multiples of 1/n, each once (so every replicate is stratified along u1 and u2), and the seed changes nothing: the rows' shifts randomise it."""
    generator = lattice_generator(count)
    assert 1 <= generator < max(2, count)
    assert math.gcd(generator, count) == 1
    points = point_set("lattice", count, np.random.SeedSequence(seed), dimensions=2)
    assert points.shape == (count, 2) and np.all((points >= 0.0) & (points < 1.0))
    for axis in range(2):
        np.testing.assert_array_equal(np.sort(np.rint(points[:, axis] * count)), np.arange(count))
    np.testing.assert_array_equal(points, point_set("lattice", count, np.random.SeedSequence(seed + 1), dimensions=2))


def test_the_lattice_of_a_fibonacci_number_is_the_fibonacci_lattice():
    """All partial quotients of F_(k-2) / F_k are 1 but the first (2) and last (2): the best there is; its mirror F_(k-1) makes the same lattice mirrored."""
    fibonacci = [1, 2]
    while fibonacci[-1] < 10**5:
        fibonacci.append(fibonacci[-1] + fibonacci[-2])
    for k in range(4, len(fibonacci)):
        assert lattice_generator(fibonacci[k]) in (fibonacci[k - 1], fibonacci[k - 2]), fibonacci[k]
