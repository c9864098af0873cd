"""The command line: ``hybrid analyze``, ``sweep``, ``recommend``, ``plan`` and ``scenes``.

Heavy modules (GL, Embree, matplotlib) are imported inside the commands so
that ``--help`` is instant. Expected problems (bad input, no GL) end with one
line on stderr and exit status 2; only bugs show a traceback.
"""

import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Annotated, Optional

import typer

from .errors import HybridError
from .scene_source import load_scene

app = typer.Typer(
    help="Measure real-time shadow and ambient-occlusion techniques against ray-traced (Embree) truth, pixel by pixel.",
    no_args_is_help=True,
    rich_markup_mode=None,  # help texts say "[default: ...]" literally
    add_completion=False,
    pretty_exceptions_enable=False,
)

SceneArg = Annotated[
    str,
    typer.Argument(help="A built-in scene name (see 'hybrid scenes') or a .toml scene file."),
]


def _overrides(settings, shadow_map_size):
    """Technique option overrides {technique: {option: value}} from --set and --shadow-map-size."""
    from .technique import TECHNIQUES, parse_setting

    overrides = {}
    if shadow_map_size is not None:
        for name, cls in TECHNIQUES.items():
            if "size" in cls.option_names():
                overrides.setdefault(name, {})["size"] = shadow_map_size
    for text in settings:
        try:
            name, key, value = parse_setting(text)
        except ValueError as err:
            raise HybridError(f"--set {err}") from None
        overrides.setdefault(name, {})[key] = value
    return overrides


def _check_settings_apply(settings, techniques):
    """A --set for a technique that will not run is a mistake, not a no-op."""
    for text in settings:
        name = text.partition(".")[0]
        if name not in techniques:
            raise HybridError(f"--set {text}: technique '{name}' is not run here (add -t {name}, or drop the setting)")


def _options_epilog():
    from .analysis import load_all
    from .technique import options_help

    load_all()
    lines = ["Technique options, set with --set TECHNIQUE.OPTION=VALUE (e.g. --set pssm.splits=4):", ""]
    return "\n\n".join(lines[:1] + [f"  {line}" for line in options_help()])


class _Progress:
    """Pass-by-pass progress on stderr: a live bar on a terminal, plain lines otherwise (CI)."""

    def __init__(self, quiet):
        from rich.console import Console

        self.console = Console(stderr=True)
        self.quiet = quiet
        self.live = self.console.is_terminal and not quiet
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
            print(f"[{index + 1}/{total}] {pass_.name} (t={elapsed:.1f}s)", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.update(self.task, completed=self.bar.tasks[0].total or 0)
            self.bar.__exit__(*exc)


@app.command(epilog=_options_epilog())
def analyze(
    scene: SceneArg = "pillars",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Run only this technique (repeatable) [default: the scene's, else all].")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A technique option, TECHNIQUE.OPTION=VALUE (repeatable; list below).")] = None,
    shadow_map_size: Annotated[Optional[int], typer.Option(min=1, help="Map size R (R x R texels per map) of every shadow-map technique.")] = None,
    edge_width: Annotated[int, typer.Option(min=0, help="Pixels from a truth shadow boundary that count as edge aliasing.")] = 2,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate (recorded in metrics.json).")] = 0,
    repeats: Annotated[int, typer.Option(min=0, help="Timed repeats after a warm-up run; times are their median.")] = 3,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
):
    """Render every technique the scene calls for, trace the truth, and write the report.

    Writes report.exr (one float32 layer per result), metrics.json, and PNG
    previews (shaded image, truth, error classes, d heat map) into --out.
    """
    from .analysis import analyze as run_analysis
    from .analysis import select_techniques
    from .gl import create_context
    from .preflight import check_gl_limits, preflight
    from .report import write_report

    loaded = load_scene(scene, resolution)
    if technique:
        loaded = replace(loaded, techniques=tuple(technique))
    techniques = select_techniques(loaded, _overrides(setting or [], shadow_map_size))
    _check_settings_apply(setting or [], techniques)
    map_sizes = [t.atlas_shape() for t in techniques.values() if hasattr(t, "atlas_shape")]
    preflight(loaded, map_sizes, source=scene)
    out = out or Path("reports") / loaded.name
    if out.exists() and not out.is_dir():
        raise HybridError(f"--out {out}: exists and is not a folder; choose another --out")
    check_gl_limits(loaded, map_sizes, create_context())
    with _Progress(quiet) as progress:
        analysis = run_analysis(loaded, techniques, seed=seed, edge_width=edge_width, repeats=repeats, on_step=progress)
    options = {"edge_width": edge_width, "seed": seed, "repeats": repeats, **{n: t.options_dict() for n, t in techniques.items()}}
    try:
        written = write_report(analysis, out, source=scene, options=options)
    except OSError as err:
        raise HybridError(f"--out {out}: cannot write the report: {err.strerror or err}") from None
    if not quiet:
        _summary(analysis.document, out, written)


SUMMARY_COLUMNS = (  # (metric, heading, format): one row per result, blank where it does not apply
    ("misclassified", "wrong", "{:.2%}"),
    ("edge_aliasing", "edge", "{:.2%}"),
    ("bias_error", "bias", "{:.2%}"),
    ("mae", "MAE", "{:.4f}"),
    ("d_median", "d med", "{:.3f}"),
)


def _summary(document, out, written):
    from rich import box
    from rich.console import Console
    from rich.table import Table

    title = f"{document['scene']} at {document['resolution'][0]}x{document['resolution'][1]}"
    caption = "wrong/edge/bias: misclassified, edge-aliasing, bias-error share of receivers; d med: median d; ms: wall per frame"
    table = Table(title=title, caption=caption, box=box.SIMPLE_HEAD)
    table.add_column("result", no_wrap=True, min_width=max(len(key) for key in document["results"]))
    for name, heading, _ in SUMMARY_COLUMNS:
        table.add_column(heading, justify="right", no_wrap=True, min_width=len("unresolved") if name == "mae" else None)
    table.add_column("ms", justify="right")
    for key, result in document["results"].items():
        metrics = result["metrics"]
        cells = [_cell(metrics.get(name), fmt) for name, _, fmt in SUMMARY_COLUMNS]
        table.add_row(key, *cells, f"{result['time_ms']['wall']:.1f}")
    console = Console(stderr=True)
    if not console.is_terminal:
        console.width = max(console.width, 110)  # a log or pipe does not wrap: keep the table whole
    console.print(table)
    console.print(f"wrote {len(written)} files to {out}/ — open {out / 'index.html'}")


def _cell(value, fmt):
    """A metric as text: blank if absent, as-is if not a number ("unresolved"), inf for a masked one."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    return fmt.format(value) if value == value and abs(value) != float("inf") else str(value)


DEFAULT_SWEEP_METRICS = ("misclassified", "edge_aliasing", "mae")


@app.command()
def sweep(
    scene: SceneArg = "pillars",
    param: Annotated[Optional[list[str]], typer.Option("--param", "-p", help="TECHNIQUE.OPTION=V1,V2,... (repeatable); each technique is swept over the product of its options.")] = None,
    file: Annotated[Optional[Path], typer.Option("--file", help="A TOML sweep file: [param] \"technique.option\" = [values]; optional scene, resolution.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE]; records go to OUT/sweep/.")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
    metric: Annotated[Optional[list[str]], typer.Option("--metric", "-m", help="Error metrics to chart against time (repeatable) [default: misclassified, edge_aliasing, mae].")] = None,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate.")] = 0,
    repeats: Annotated[int, typer.Option(min=0, help="Timed repeats after a warm-up run; times are their median.")] = 3,
    workers: Annotated[int, typer.Option(min=0, help="Run configurations on a local Dask cluster of N worker processes.")] = 0,
    scheduler: Annotated[Optional[str], typer.Option(help="Run configurations on the Dask cluster at this address (tcp://HOST:PORT).")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
):
    """Sweep technique options: each setting's error against truth and its cost, Pareto fronts, CSV and charts.

    Truth is computed once and reused. Each configuration is stored as it
    finishes; an interrupted sweep run again skips what it has.
    """
    from functools import partial

    from .pareto import plot_fronts, write_front_files
    from .sweep import SweepStore, configurations, load_sweep_file, parse_params, run_configuration

    params = list(param or [])
    if file is not None:
        data, file_params = load_sweep_file(file)
        params += file_params
        scene = data.get("scene", scene)
        resolution = resolution or ("x".join(str(v) for v in data["resolution"]) if "resolution" in data else None)
    if not params:
        raise HybridError("sweep: give at least one --param TECHNIQUE.OPTION=V1,V2 (or --file)")
    try:
        grid = parse_params(params)
    except ValueError as err:
        raise HybridError(f"--param {err}") from None
    loaded = load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name
    size = [loaded.camera.width, loaded.camera.height]
    store = SweepStore(out, _sweep_identity(loaded, scene, size, seed))
    todo = configurations(grid)
    pending = [c for c in todo if not store.done(c)]
    _say(quiet, f"sweep of {loaded.name}: {len(todo)} configurations, {len(todo) - len(pending)} already stored")
    run = partial(run_configuration, scene, tuple(size), seed, repeats)
    with _SweepProgress(quiet, len(pending)) as progress, _dask_client(workers, scheduler) as client:
        from .sweep import run_sweep

        run_sweep(store, pending, run, client=client, on_done=progress)
    records = store.records()
    metrics = list(metric or DEFAULT_SWEEP_METRICS)
    write_front_files(out, records, metrics)
    renderer = next((r["renderer"] for r in records if r.get("renderer")), "unknown renderer")
    title = f"({loaded.name}, {size[0]}x{size[1]})"
    charts = [plot_fronts(out, records, m, renderer=renderer, title=title) for m in metrics]
    _say(quiet, f"wrote {out}/pareto.csv, pareto.json and {', '.join(c + '.png/.svg' for c in charts)}")
    _refresh_html(out)


def _refresh_html(out):
    """Re-write index.html of an analysed report folder, so it shows the sweep's charts too."""
    import json

    from .html_report import write_html_report

    metrics = out / "metrics.json"
    if metrics.is_file():
        write_html_report(out, json.loads(metrics.read_text()), sorted(out.glob("*.png")))


def _sweep_identity(loaded, source, size, seed):
    """What a stored record must match to be reused: scene, resolution, seed and hybrid's version."""
    import hashlib

    from . import __version__

    identity = {"scene": loaded.name, "source": source, "resolution": list(size), "seed": seed, "hybrid": __version__}
    if Path(source).is_file():  # an edited scene file is another scene
        identity["scene_sha256"] = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return identity


def _say(quiet, text):
    if not quiet:
        print(text, file=sys.stderr, flush=True)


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


@app.command()
def recommend(
    scene: SceneArg = "pillars",
    metric: Annotated[str, typer.Option(help="The error metric the budget is on.")] = "edge_aliasing",
    max_error: Annotated[float, typer.Option(help="The largest acceptable value of --metric.")] = 0.01,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder of the sweep [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="The sweep's image size, if not the scene's.")] = None,
    seed: Annotated[int, typer.Option(help="The sweep's seed.")] = 0,
):
    """The cheapest measured configuration within an error budget (from a finished `hybrid sweep`).

    Exit status 0 when one meets the budget, 1 when none does (the closest is named).
    """
    from .recommend import describe
    from .recommend import recommend as choose
    from .sweep import SweepStore

    loaded = load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name
    store = SweepStore(out, _sweep_identity(loaded, scene, [loaded.camera.width, loaded.camera.height], seed))
    records = store.records()
    if not records:
        raise HybridError(f"no sweep of {loaded.name} at this resolution and seed in {out}/sweep; run 'hybrid sweep {scene}' first")
    best, closest = choose(records, metric, max_error)
    if closest is None:
        raise HybridError(f"--metric {metric}: no stored configuration measured it")
    if best is not None:
        print(f"cheapest within {metric} <= {max_error}: {describe(best, metric)}")
        return
    print(f"no measured configuration meets {metric} <= {max_error}; closest: {describe(closest, metric)}")
    raise typer.Exit(1)


@app.command("plan")
def plan_command(
    scene: SceneArg = "pillars",
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Plan only this technique (repeatable), as analyze -t.")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A technique option, TECHNIQUE.OPTION=VALUE, as analyze --set.")] = None,
):
    """Print the passes an analysis of SCENE runs, in order, and why each is needed."""
    from .analysis import build_graph, select_techniques
    from .graph import plan

    loaded = load_scene(scene, None)
    if technique:
        loaded = replace(loaded, techniques=tuple(technique))
    techniques = select_techniques(loaded, _overrides(setting or [], None))
    _check_settings_apply(setting or [], techniques)
    passes, requested = build_graph(loaded, techniques)
    the_plan = plan(passes, requested)
    skipped = [p.name for p in passes if p.name not in {s.pass_.name for s in the_plan.steps}]
    print(f"plan for {loaded.name}: {len(the_plan.steps)} passes")
    print(the_plan.describe())
    if skipped:
        print(f"not needed, not run: {', '.join(skipped)}")


@app.command()
def scenes():
    """List the built-in scenes."""
    from .builtin_scenes import BUILTIN_SCENES, DEFAULT_SCENE

    width = max(len(name) for name in BUILTIN_SCENES)
    for name, (description, _) in BUILTIN_SCENES.items():
        default = " [default]" if name == DEFAULT_SCENE else ""
        print(f"{name:<{width}}  {description}{default}")


def main():
    """Entry point: run the app, turning a HybridError into one line and exit status 2."""
    try:
        app()
    except HybridError as err:
        print(f"hybrid: error: {err}", file=sys.stderr)
        sys.exit(2)
