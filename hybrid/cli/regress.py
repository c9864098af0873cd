"""``hybrid regress``: hold techniques, your shaders' output or your engine's buffers to their measured accuracy."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.errors import HybridError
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

    from ..pipeline.regress import evaluate, load_baseline, run_checks
    from ..pipeline.regress import update as update_values

    document = load_baseline(baseline)
    say = (lambda label: None) if quiet else (lambda label: print(f"check {label}", file=sys.stderr, flush=True))
    runs = run_checks(document, baseline.parent, on_check=say)
    if update:
        before = baseline.read_text()
        after = update_values(document, runs).as_string()
        baseline.write_text(after)
        diff = difflib.unified_diff(before.splitlines(), after.splitlines(), str(baseline), f"{baseline} (updated)", lineterm="")
        print("\n".join(diff) or f"{baseline}: no stored value changed")
        return
    outcomes = evaluate(runs)
    _table(outcomes)
    failed = sorted({o.check for o in outcomes if not o.held})
    if failed:
        written = _reports(runs, failed, out or Path("reports") / "regress", baseline)
        print(f"{len(failed)} of {len(runs)} checks regressed; their reports: {', '.join(map(str, written))}")
        raise typer.Exit(1)
    print(f"all {len(outcomes)} bounds of {len(runs)} checks held")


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
    console = Console()
    if not console.is_terminal:
        console.width = max(console.width, 140)
    console.print(table)


def _reports(runs, failed, out, baseline):
    from ..report.write import write_report

    written = []
    for run in runs:
        if run.label in failed:
            folder = out / run.label.replace(":", "-").replace("/", "-")
            try:
                write_report(run.analysis, folder, source=str(baseline), options={})
            except OSError as err:
                raise HybridError(f"--out {folder}: cannot write the report: {err.strerror or err}") from None
            written.append(folder)
    return written
