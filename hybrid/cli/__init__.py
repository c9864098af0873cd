"""The command line: one module per command (``analyze``, ``compare``, ``export``, ``regress``, ``sweep``, ``recommend``, ``plan``, ``scenes``).

Heavy modules (GL, Embree, SciPy, trimesh, matplotlib) are imported inside the
commands, so ``hybrid --help`` and ``hybrid scenes`` stay instant. Expected
problems (bad input, no GL) end with one line on stderr and exit status 2;
only bugs show a traceback.
"""

import sys

from ..errors import HybridError
from . import analyze, compare, export, plan, recommend, regress, scenes, sweep  # noqa: F401  (each registers its command)
from .common import app

__all__ = ["app", "main"]


def main():
    """Entry point: run the app, turning a HybridError into one line and exit status 2."""
    try:
        app()
    except HybridError as err:
        print(f"hybrid: error: {err}", file=sys.stderr)
        sys.exit(2)
