"""``hybrid plan``: the passes an analysis runs, in order, which effect each serves and what needs it."""

from typing import Annotated, Optional

import typer

from .common import SceneArg, app, overrides


@app.command("plan")
def plan_command(
    scene: SceneArg = "pillars",
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Plan only this technique (repeatable), as analyze -t.")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A technique option, TECHNIQUE.OPTION=VALUE, as analyze --set.")] = None,
):
    """Print the passes an analysis of SCENE runs, in order, and why each is needed."""
    from ..api import load_scene, select_producers
    from ..core.graph import plan
    from ..pipeline.analysis import build_graph

    loaded, techniques = select_producers(load_scene(scene), technique, overrides(setting or [], None))
    graph = build_graph(loaded, techniques)
    the_plan = plan(list(graph.passes.values()), [*graph.requested, *graph.measured])
    skipped = [name for name in graph.passes if name not in {s.pass_.name for s in the_plan.steps}]
    print(f"plan for {loaded.name} (effects: {', '.join(loaded.effects)}): {len(the_plan.steps)} passes")
    for note in loaded.notes:  # the defaults the scene took, and where they came from
        print(f"default: {note}")
    print(the_plan.describe(graph.effects))
    if skipped:
        print(f"not needed, not run: {', '.join(skipped)}")
