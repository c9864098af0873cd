"""``hybrid recommend``: the cheapest measured configuration within an error budget."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import HybridError
from ..compare.error_classes import DEFAULT_EDGE_WIDTH
from .common import SceneArg, TruthOption, analysis_settings, app
from .sweep import sweep_identity


@app.command()
def recommend(
    scene: SceneArg = "pillars",
    metric: Annotated[str, typer.Option(help="The error metric the budget is on.")] = "edge_aliasing",
    max_error: Annotated[float, typer.Option(help="The largest acceptable value of --metric.")] = 0.01,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder of the sweep [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="The sweep's image size, if not the scene's.")] = None,
    seed: Annotated[int, typer.Option(help="The sweep's seed.")] = 0,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
):
    """The cheapest measured configuration within an error budget (from a finished `hybrid sweep`).

    Exit status 0 when one meets the budget, 1 when none does (the closest is named).
    """
    from ..pipeline.sweep import SweepStore
    from ..report.recommend import describe
    from ..report.recommend import recommend as choose
    from ..scene.source import load_scene

    import math

    if not math.isfinite(max_error):
        raise HybridError(f"--max-error {max_error}: give a finite number")
    loaded = load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name
    settings = analysis_settings(loaded, edge_width=DEFAULT_EDGE_WIDTH, seed=seed, truth=truth)
    store = SweepStore(out, sweep_identity(loaded, scene, [loaded.camera.width, loaded.camera.height], settings))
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
