"""``requires-python`` in pyproject.toml is what the code needs: vermin's minimum for hybrid/ and reference/."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_requires_python_is_the_minimum_version_the_code_needs():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    floor = re.fullmatch(r">=\s*(\d+\.\d+)", declared.strip()).group(1)
    done = subprocess.run(
        [str(Path(sys.executable).parent / "vermin"), "--no-tips", "--eval-annotations", "hybrid", "reference"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    needed = re.search(r"Minimum required versions: (?:~?2\.\d+, )?~?(\d+\.\d+)", done.stdout).group(1)
    assert floor == needed, f"pyproject says >={floor}, the code needs {needed}"
