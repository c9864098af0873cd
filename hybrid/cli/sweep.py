"""``hybrid sweep``: technique options against error and cost, Pareto fronts, CSV and charts."""

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.errors import HybridError
from ..pipeline.sweep import DEFAULT_METRICS
from .common import SceneArg, TruthOption, app, say, truth_values

_DEFAULTS_HELP = "; ".join(f"{effect.replace('_', ' ')}: {', '.join(metrics)}" for effect, metrics in DEFAULT_METRICS.items())


@app.command()
def sweep(
    scene: SceneArg = "pillars",
    param: Annotated[Optional[list[str]], typer.Option("--param", "-p", help="TECHNIQUE.OPTION=V1,V2,... (repeatable); each technique is swept over the product of its options. light.NAME.KEY=V1,V2 (KEY radius, width, height, intensity) sweeps the scene: every configuration in every variant, each with its own truth.")] = None,
    file: Annotated[Optional[Path], typer.Option("--file", help="A TOML sweep file: [param] \"technique.option\" = [values]; optional scene, resolution.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE]; records go to OUT/sweep/.")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
    metric: Annotated[Optional[list[str]], typer.Option("--metric", "-m", help=f"Error metrics to chart against time (repeatable); one no configuration measured is an error naming those measured [default: by the effect swept, {_DEFAULTS_HELP}].")] = None,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate.")] = 0,
    repeats: Annotated[int, typer.Option(min=0, help="Timed repeats after a warm-up run; times are their median.")] = 3,
    workers: Annotated[int, typer.Option(min=0, help="Run configurations on a local Dask cluster of N worker processes.")] = 0,
    scheduler: Annotated[Optional[str], typer.Option(help="Run configurations on the Dask cluster at this address (tcp://HOST:PORT).")] = None,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
    no_charts: Annotated[bool, typer.Option("--no-charts", help="Draw no chart: pareto.csv and pareto.json alone.")] = False,
):
    """Sweep technique options: each setting's error against truth and its cost, Pareto fronts, CSV and charts.

    Truth is computed once and reused. Each configuration is stored as it
    finishes; an interrupted sweep run again skips what it has.
    """
    from .. import api
    from ..pipeline.sweep import load_sweep_file

    params, truth = list(param or []), truth_values(truth)
    if file is not None:
        data, file_params = load_sweep_file(file)
        params += file_params
        truth = {**data.get("truth", {}), **truth}  # the command line's over the file's, typed values both
        scene = data.get("scene", scene)
        resolution = resolution or (tuple(data["resolution"]) if "resolution" in data else None)
    if not params:
        raise HybridError("sweep: give at least one --param TECHNIQUE.OPTION=V1,V2 (or --file)")
    warning = shared_cores_warning(workers) if workers > 1 and not scheduler else None
    with _SweepProgress(quiet, warning) as progress:
        done = api.sweep(scene, params, out=out, resolution=resolution, metrics=metric, truth=truth, seed=seed, repeats=repeats,
                         workers=workers, scheduler=scheduler, on_progress=progress, on_note=lambda text: say(quiet, text), charts=not no_charts)  # fmt: skip
    say(quiet, f"wrote {done.folder}/pareto.csv, pareto.json" + "".join(f", {c}.png/.svg" for c in done.charts))


class _SweepProgress:
    """A bar with ETA on a terminal, one line per configuration otherwise; ``warning`` said, quiet or not, once configurations run.

    Not before: a sweep refused by its checks is one line.
    """

    def __init__(self, quiet, warning=None):
        from rich.console import Console

        self.console, self.quiet, self.bar, self.warning = Console(stderr=True, emoji=False), quiet, None, warning

    def __enter__(self):
        return self

    def __call__(self, done, total, configuration):
        if self.warning:
            say(False, self.warning)
            self.warning = None
        if self.console.is_terminal and not self.quiet and self.bar is None:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(), console=self.console)
            self.bar.__enter__()
            self.task = self.bar.add_task("sweep", total=total)
        if self.bar is not None:
            self.bar.update(self.task, completed=done, description=configuration.describe())
        elif not self.quiet:
            print(f"[{done}/{total}] {configuration.describe()}", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)


def shared_cores_warning(workers, cores=None):
    """The line said when local sweep workers share one machine: their timings distort each other, their errors do not."""
    import os

    cores = cores or os.cpu_count() or 1
    return (f"warning: {workers} sweep workers share this machine's {cores} cores: each configuration's times are "
            "measured while others run, so compare them only within this sweep (errors and d are unaffected)")  # fmt: skip
