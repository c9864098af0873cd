"""``hybrid recommend``: the cheapest measured configuration within an error budget."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.errors import HybridError
from .common import SceneArg, TruthOption, app, truth_values


@app.command()
def recommend(
    scene: SceneArg = "pillars",
    metric: Annotated[Optional[str], typer.Option(help="The error metric the budget is on [default: the swept effect's headline: misclassified, rmse_penumbra, rmse_occluded or mae].")] = None,
    max_error: Annotated[float, typer.Option(help="The largest acceptable value of --metric.")] = 0.01,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder of the sweep [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="The sweep's image size, if not the scene's.")] = None,
    seed: Annotated[int, typer.Option(help="The sweep's seed.")] = 0,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
):
    """The cheapest measured configuration within an error budget (from a finished `hybrid sweep`).

    Exit status 0 when one meets the budget, 1 when none does (the closest is named).
    A sweep over the scene (light.NAME.KEY) is answered for each variant; exit 1 if any has none.
    """
    from ..pipeline.analysis import Settings
    from ..pipeline.sweep import SweepStore, default_metrics, sweep_identity
    from ..report.recommend import describe
    from ..report.recommend import recommend as choose
    from ..report.recommend import variants
    from ..scene.source import load_scene

    import math

    if not math.isfinite(max_error):
        raise HybridError(f"--max-error {max_error}: give a finite number")
    loaded = load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name
    settings = Settings.for_scene(loaded, seed=seed, truth=truth_values(truth))  # the sweep's, whose records it reads
    store = SweepStore(out, sweep_identity(loaded, scene, [loaded.camera.width, loaded.camera.height], settings))
    records = store.records()
    if not records:
        raise HybridError(f"no sweep of {loaded.name} at this resolution and seed in {out}/sweep; run 'hybrid sweep {scene}' first")
    metric = metric or default_metrics(records)[0]
    answers = {label: choose(group, metric, max_error) for label, group in variants(records).items()}
    if all(closest is None for _, closest in answers.values()):
        raise HybridError(f"--metric {metric}: no stored configuration measured it")
    met = True
    for label, (best, closest) in answers.items():  # a scene variant (a light's size) is its own question
        where = f" in {label}" if label else ""
        if best is not None:
            print(f"cheapest within {metric} <= {max_error}{where}: {describe(best, metric)}")
        elif closest is not None:
            print(f"no measured configuration meets {metric} <= {max_error}{where}; closest: {describe(closest, metric)}")
            met = False
    if not met:
        raise typer.Exit(1)
