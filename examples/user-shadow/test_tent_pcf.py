"""The user-shader example: tent_pcf.glsl measured against the truth from a test, as a user's CI would."""

from pathlib import Path

from hybrid.techniques import resolve
from hybrid.testing import assert_close_to_truth

HERE = Path(__file__).parent


def test_tent_pcf_keeps_misclassification_under_one_percent():
    name = resolve([str(HERE / "tent_pcf.glsl")])[0]
    assert_close_to_truth(str(HERE / "scene.toml"), name, metric="misclassified", max_error=0.01, options={"size": 1024, "width": 3})
