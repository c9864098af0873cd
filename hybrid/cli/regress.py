"""``hybrid regress``: hold techniques, your shaders' output or your engine's buffers to their measured accuracy."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import app


@app.command()
def regress(
    baseline: Annotated[Path, typer.Argument(help="A baseline TOML: [[check]] tables with scene, technique (or external), metrics bounds.")],
    update: Annotated[bool, typer.Option("--update", help="Rewrite every stored value with the value measured now, and show the diff.")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Where the reports of failing checks go [default: reports/regress].")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
):
    """Run every check of BASELINE; exit 0 when all hold, 1 when any regressed (its report is written), 2 on bad input.

    Metrics against a sampled truth (AO) are tested against the truth's
    noise, corrected for the number of such tests (family-wise false alarms
    at most 5%); see the docstring of hybrid/pipeline/regress.py.
    """
    import difflib
    import sys

    from .. import api
    from ..report.atomic import atomic_write_text
    from ..report.out_folder import writable_folder

    out = out or Path("reports") / "regress"
    if not update:
        writable_folder(out)  # where a failing check's report goes: checked before the checks run
    say = (lambda label: None) if quiet else (lambda label: print(f"check {label}", file=sys.stderr, flush=True))
    regression = api.regress(baseline, on_check=say)
    if update:
        before, after = baseline.read_text(), regression.updated()
        atomic_write_text(baseline, after)  # a kill mid-write keeps the old baseline, never half of one
        diff = difflib.unified_diff(before.splitlines(), after.splitlines(), str(baseline), f"{baseline} (updated)", lineterm="")
        print("\n".join(diff) or f"{baseline}: no stored value changed")
        return
    _table(regression.outcomes)
    if not regression.held:
        written = regression.write_reports(out)
        print(f"{len(regression.failed)} of {len(regression.runs)} checks regressed; their reports: {', '.join(map(str, written))}")
        raise typer.Exit(1)
    print(f"all {len(regression.outcomes)} bounds of {len(regression.runs)} checks held")


def _table(outcomes):
    from rich import box
    from rich.console import Console
    from rich.table import Table

    table = Table(box=box.SIMPLE_HEAD)
    for heading in ("check", "metric", "value", "bound", "status"):
        table.add_column(heading, no_wrap=heading != "status")
    for o in outcomes:
        value = f"{o.value:.6g}" if isinstance(o.value, float) else str(o.value)
        status = ("held" if o.held else "REGRESSED") + (f": {o.note}" if o.note else "")
        table.add_row(o.check, o.metric, value, o.bound, status)
    console = Console(emoji=False)
    if not console.is_terminal:
        console.width = max(console.width, 140)
    console.print(table)
