"""The project's own regression suite: every built-in technique on every built-in scene holds its measured accuracy."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from hybrid.cli import app

BASELINE = Path(__file__).with_name("builtins.toml")


@pytest.mark.gl
def test_every_builtin_technique_holds_its_baseline_on_every_builtin_scene(tmp_path):
    result = CliRunner().invoke(app, ["regress", str(BASELINE), "-q", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "REGRESSED" not in result.output
