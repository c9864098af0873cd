"""hybrid.testing.assert_close_to_truth: passes within the bound, fails naming metric, value, bound and images."""

import pytest

from hybrid.testing import assert_close_to_truth


def test_a_technique_within_its_bound_passes(gl_ctx):
    assert_close_to_truth("sphere-over-plane", "shadow_map", metric="misclassified", max_error=0.01, options={"size": 1024}, resolution=(96, 72))


def test_a_technique_beyond_its_bound_fails_with_a_message_that_says_where_to_look(gl_ctx, tmp_path):
    with pytest.raises(AssertionError) as failure:
        assert_close_to_truth("sphere-over-plane", "shadow_map", metric="misclassified", max_error=1e-6,
                              options={"size": 64}, resolution=(96, 72), out=tmp_path)  # fmt: skip
    message = str(failure.value)
    assert "misclassified" in message and "1e-06" in message and str(tmp_path) in message
    assert (tmp_path / "shadow_map-sun.error_class.png").is_file() and (tmp_path / "truth.png").is_file()
