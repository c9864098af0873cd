"""The command line: ``hybrid analyze``, ``hybrid plan``, ``hybrid scenes``.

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

app = typer.Typer(
    help="Measure real-time shadow techniques against ray-traced (Embree) truth, pixel by pixel.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

SceneArg = Annotated[
    str,
    typer.Argument(help="A built-in scene name (see 'hybrid scenes') or a .toml scene file."),
]


def _load_scene(scene, resolution):
    from .builtin_scenes import builtin_scene
    from .scene_file import load_scene_file

    loaded = load_scene_file(scene) if scene.endswith(".toml") or Path(scene).is_file() else builtin_scene(scene)
    if resolution:
        width, height = _parse_resolution(resolution)
        loaded = loaded.with_resolution(width, height)
    return loaded


def _parse_resolution(text):
    from .scene_file import MAX_RESOLUTION

    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise HybridError(f"--resolution {text}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if width <= 0 or height <= 0:
        raise HybridError(f"--resolution {text}: width and height must be positive")
    if width > MAX_RESOLUTION or height > MAX_RESOLUTION:
        raise HybridError(f"--resolution {text}: width and height must be at most {MAX_RESOLUTION}")
    return width, height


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
            raise HybridError(str(err)) from None
        overrides.setdefault(name, {})[key] = value
    return overrides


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

    loaded = _load_scene(scene, resolution)
    if technique:
        loaded = replace(loaded, techniques=tuple(technique))
    techniques = select_techniques(loaded, _overrides(setting or [], shadow_map_size))
    map_sizes = [t.options.size for t in techniques.values() if hasattr(t.options, "size")]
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


def _summary(document, out, written):
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{document['scene']} at {document['resolution'][0]}x{document['resolution'][1]}")
    for column in ("result", "misclassified", "edge aliasing", "bias error", "d median", "wall ms"):
        table.add_column(column, justify="right" if column != "result" else "left")
    for key, result in document["results"].items():
        m = result["metrics"]

        def cell(name, fmt="{:.3%}"):
            return fmt.format(m[name]) if name in m else ""

        table.add_row(key, cell("misclassified"), cell("edge_aliasing"), cell("bias_error"), cell("d_median", "{:.3f}"), f"{result['time_ms']['wall']:.1f}")
    console = Console(stderr=True)
    console.print(table)
    console.print(f"wrote {len(written)} files to {out}/")


@app.command("plan")
def plan_command(scene: SceneArg = "pillars"):
    """Print the passes an analysis of SCENE runs, in order, and why each is needed."""
    from .analysis import build_graph, select_techniques
    from .graph import plan

    loaded = _load_scene(scene, None)
    passes, requested = build_graph(loaded, select_techniques(loaded))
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
