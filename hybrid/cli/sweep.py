"""``hybrid sweep``: technique options against error and cost, Pareto fronts, CSV and charts."""

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..compare.error_classes import DEFAULT_EDGE_WIDTH
from ..core.errors import HybridError
from ..pipeline.sweep import DEFAULT_METRICS, default_metrics
from .common import SceneArg, TruthOption, analysis_settings, app, say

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
):
    """Sweep technique options: each setting's error against truth and its cost, Pareto fronts, CSV and charts.

    Truth is computed once and reused. Each configuration is stored as it
    finishes; an interrupted sweep run again skips what it has.
    """
    from functools import partial

    from ..pipeline.sweep import SweepStore, configurations, load_sweep_file, parse_params, run_configuration, run_sweep, with_default_techniques
    from ..report.pareto import coinciding, plot_fronts, remove_other_charts, write_front_files
    from ..scene.source import load_scene
    from ..scene.variants import apply_scene_settings

    params, truth = list(param or []), list(truth or [])
    if file is not None:
        data, file_params = load_sweep_file(file)
        params += file_params
        truth = [f"{key}={value}" for key, value in data.get("truth", {}).items()] + truth
        scene = data.get("scene", scene)
        resolution = resolution or ("x".join(str(v) for v in data["resolution"]) if "resolution" in data else None)
    if not params:
        raise HybridError("sweep: give at least one --param TECHNIQUE.OPTION=V1,V2 (or --file)")
    try:
        grid = parse_params(params)
    except ValueError as err:
        raise HybridError(f"--param {err}") from None
    loaded = load_scene(scene, resolution)
    grid = with_default_techniques(grid, loaded)
    out = out or Path("reports") / loaded.name
    if out.exists() and not out.is_dir():
        raise HybridError(f"--out {out}: exists and is not a folder; choose another --out")
    size = [loaded.camera.width, loaded.camera.height]
    settings = analysis_settings(loaded, edge_width=DEFAULT_EDGE_WIDTH, seed=seed, truth=truth)
    store = SweepStore(out, sweep_identity(loaded, scene, size, settings))
    todo = configurations(grid)
    for variant in dict.fromkeys(c.scene for c in todo):
        apply_scene_settings(loaded, variant)  # a light the scene lacks is an error now, not mid-sweep
    with store.hold():
        pending = [c for c in todo if not store.done(c)]
        say(quiet, f"sweep of {loaded.name}: {len(todo)} configurations, {len(todo) - len(pending)} already stored")
        if workers > 1 and not scheduler:
            say(False, shared_cores_warning(workers))
        run = partial(run_configuration, scene, tuple(size), settings, repeats)
        with _SweepProgress(quiet, len(pending)) as progress, _dask_client(workers, scheduler) as client:
            run_sweep(store, pending, run, client=client, on_done=progress)
    records = store.records()
    metrics = charted_metrics(records, metric, quiet)
    write_front_files(out, records, metrics)
    renderer = next((r["renderer"] for r in records if r.get("renderer")), "unknown renderer")
    title = f"({loaded.name}, {size[0]}x{size[1]})"
    charts = [plot_fronts(out, records, m, renderer=renderer, title=title, same=same) for m, same in coinciding(records, metrics).items()]
    remove_other_charts(out, charts)
    say(quiet, f"wrote {out}/pareto.csv, pareto.json" + "".join(f", {c}.png/.svg" for c in charts))
    _refresh_html(out)


def charted_metrics(records, asked, quiet):
    """The metrics to chart: ``asked`` (--metric), else the defaults of the effects swept; only those some configuration measured.

    An asked-for metric no configuration measured is a usage error (exit 2)
    naming the ones measured, before any file is written; a default one is
    left out, said in one line.
    """
    from ..report.pareto import measured_metrics

    measured = measured_metrics(records)
    wanted = list(dict.fromkeys(asked or default_metrics(records)))
    missing = [m for m in wanted if m not in measured]
    if asked and missing:
        raise HybridError(f"--metric {missing[0]}: {_not_measured(records, missing[0])}; measured: {', '.join(measured) or 'nothing'} (the records are kept)")
    for m in missing:
        say(quiet, f"no chart of {m}: {_not_measured(records, m)}")
    return [m for m in wanted if m in measured]


def _not_measured(records, metric):
    """Why ``metric``, which no record measured, has no chart."""
    from ..report.pareto import unresolved

    count = unresolved(records, metric)
    return "no configuration measured it" + (f" ({count} of {len(records)} results have it unresolved: a finer --truth resolves it)" if count else "")


def _refresh_html(out):
    """Re-write index.html of an analysed report folder, so it shows the sweep's charts too."""
    import json

    from ..report.html import write_html_report

    metrics = out / "metrics.json"
    if metrics.is_file():
        write_html_report(out, json.loads(metrics.read_text()), sorted(out.glob("*.png")))


def sweep_identity(loaded, source, size, settings):
    """What a stored record must match to be reused: scene, resolution, analysis settings and hybrid's version."""
    import hashlib
    from dataclasses import asdict

    from .. import __version__

    identity = {"scene": loaded.name, "source": source, "resolution": list(size), "seed": settings.seed, "hybrid": __version__}
    if settings.ao_truth != type(settings.ao_truth)():  # records of the default truth keep their identity
        identity["truth"] = asdict(settings.ao_truth)
    if Path(source).is_file():  # an edited scene file is another scene
        identity["scene_sha256"] = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return identity


class _SweepProgress:
    """A bar with ETA on a terminal, one line per configuration otherwise."""

    def __init__(self, quiet, total):
        from rich.console import Console

        self.console, self.quiet, self.total, self.count, self.bar = Console(stderr=True), quiet, total, 0, None

    def __enter__(self):
        if self.console.is_terminal and not self.quiet and self.total:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(), console=self.console)
            self.bar.__enter__()
            self.task = self.bar.add_task("sweep", total=self.total)
        return self

    def __call__(self, configuration):
        self.count += 1
        if self.bar is not None:
            self.bar.update(self.task, advance=1, description=configuration.describe())
        elif not self.quiet:
            print(f"[{self.count}/{self.total}] {configuration.describe()}", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)


def shared_cores_warning(workers, cores=None):
    """The line said when local sweep workers share one machine: their timings distort each other, their errors do not."""
    import os

    cores = cores or os.cpu_count() or 1
    return (f"warning: {workers} sweep workers share this machine's {cores} cores: each configuration's times are "
            "measured while others run, so compare them only within this sweep (errors and d are unaffected)")  # fmt: skip


class _dask_client:
    """A Dask client for --workers N (a local cluster) or --scheduler ADDRESS; None for a local loop."""

    def __init__(self, workers, scheduler):
        self.workers, self.scheduler, self.client, self.cluster = workers, scheduler, None, None

    def __enter__(self):
        if not self.workers and not self.scheduler:
            return None
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError) as err:
                raise HybridError(f"--scheduler {self.scheduler}: cannot connect: {err}") from None
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True, dashboard_address=None)
            self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
