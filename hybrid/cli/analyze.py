"""``hybrid analyze``: render the techniques a scene calls for, trace the truth, compare, write the report."""

import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import SceneArg, TruthOption, app, overrides, say, truth_values


def options_epilog():
    from ..techniques import options_help

    lines = ["Technique options, set with --set TECHNIQUE.OPTION=VALUE (e.g. --set pssm.splits=4):", ""]
    return "\n\n".join(lines[:1] + [f"  {line}" for line in options_help()])


class Progress:
    """Pass-by-pass progress on stderr: a live bar on a terminal, plain lines otherwise (CI)."""

    def __init__(self, quiet, verbose=False):
        from rich.console import Console

        self.console = Console(stderr=True, emoji=False)  # "shadow_map:sun:" is a result key, not the emoji code :sun:
        self.quiet, self.verbose = quiet, verbose
        self.live = self.console.is_terminal and not quiet and not verbose
        self.start = time.perf_counter()
        self.bar = None

    def __enter__(self):
        if self.live:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(), console=self.console)
            self.bar.__enter__()
            self.task = self.bar.add_task("planning", total=None)
        return self

    def __call__(self, index, total, pass_):
        if self.bar is not None:
            self.bar.update(self.task, total=total, completed=index, description=f"[{index + 1}/{total}] {pass_.name}")
        elif not self.quiet:
            elapsed = time.perf_counter() - self.start
            what = f": {pass_.description}" if self.verbose and getattr(pass_, "description", "") else ""
            print(f"[{index + 1}/{total}] {pass_.name} (t={elapsed:.1f}s){what}", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.update(self.task, completed=self.bar.tasks[0].total or 0)
            self.bar.__exit__(*exc)


@app.command(epilog=options_epilog())
def analyze(
    scene: SceneArg = "pillars",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Run only this technique (repeatable): a name, or a .glsl file of your own (see docs/user-shaders.md); 'truth' runs none, only the truths [default: the scene's, else its effects' techniques].")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A technique option, TECHNIQUE.OPTION=VALUE (repeatable; list below).")] = None,
    shadow_map_size: Annotated[Optional[int], typer.Option(min=1, help="Map size R (R x R texels per map) of every shadow-map technique.")] = None,
    edge_width: Annotated[int, typer.Option(min=0, help="Pixels from a truth shadow boundary that count as edge aliasing.")] = 2,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate (recorded in metrics.json).")] = 0,
    repeats: Annotated[int, typer.Option(min=0, help="Timed repeats after a warm-up run; times are their median.")] = 3,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
    json: Annotated[bool, typer.Option("--json", help="Print the results as JSON on stdout (each result's metrics and times) instead of the table.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress or messages on stderr (the results still go to stdout).")] = False,
    verbose: Annotated[bool, typer.Option("--verbose", "-v", help="Progress lines (never a live bar) that say what each pass does.")] = False,
    no_previews: Annotated[bool, typer.Option("--no-previews", help="Write no PNG previews: report.exr, metrics.json and index.html's tables alone.")] = False,
):
    """Render every technique the scene calls for, trace the truth, and write the report.

    Writes report.exr (one float32 layer per result), metrics.json, and PNG
    previews (shaded image, truth, error classes, d heat map) into --out.
    """
    from .. import api

    loaded = api.load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name
    with Progress(quiet or json, verbose) as progress:
        report = api.analyze(loaded, technique, options=overrides(setting or [], None), shadow_map_size=shadow_map_size, edge_width=edge_width,
                             truth=truth_values(truth), seed=seed, repeats=repeats, on_step=progress, out=out, source=scene, previews=not no_previews)  # fmt: skip
    say_notes(loaded, quiet or json)
    show(report, out, json=json, quiet=quiet)


def say_notes(loaded, quiet):
    """The defaults the scene took, on stderr, once the run is through (a refused input stays one line)."""
    for note in loaded.notes:
        say(quiet, f"note: {note}")


def show(report, out, *, json, quiet):
    """The results on stdout, as JSON or as the ranked tables, shared by analyze and compare; ``quiet`` hides only what goes to stderr."""
    if json:
        from ..report.metrics_json import dumps

        print(dumps({key: report.document[key] for key in ("scene", "resolution", "seed", "compile_ms", "results")}))
        return
    print_summary(report)
    say(quiet, f"wrote {len(report.files)} files to {out}/ — open {out / 'index.html'}")


def print_summary(report):
    """One ranked table per effect with its sentence, then the costs outside the techniques (:mod:`hybrid.report.ranking`)."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    document = report.document
    console = Console(emoji=False)  # results on stdout (result keys such as "pcss:sun:" are no emoji codes); progress and messages on stderr
    if not console.is_terminal:
        console.width = max(console.width, 110)  # a log or pipe does not wrap: keep the tables whole
    console.print(f"[bold]{document['scene']} at {document['resolution'][0]}x{document['resolution'][1]}[/bold]")
    for table in report.summary:
        grid = Table(title=f"{table.title}: ranked by {table.metric}", title_justify="left", box=box.SIMPLE_HEAD)
        grid.add_column("#", justify="right")
        grid.add_column("result", no_wrap=True)
        for heading in table.columns:
            grid.add_column(heading, justify="right", no_wrap=True)
        grid.add_column("ms", justify="right")
        for place, row in enumerate(table.rows, 1):
            grid.add_row(str(place) if row.value is not None else "", row.key, *table.cells(row), f"{row.wall_ms:.1f}")
        console.print(grid)
        console.print(table.verdict, soft_wrap=False)
        console.print()
    spent = report.costs
    if spent:
        grid = Table(title="costs outside the techniques", title_justify="left", box=box.SIMPLE_HEAD)
        for heading in ("of", "what", "ms"):
            grid.add_column(heading, justify="right" if heading == "ms" else "left")
        for cost in spent:
            grid.add_row(cost.key, cost.what, f"{cost.ms:.1f}")
        console.print(grid)
