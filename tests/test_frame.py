"""The frame's GL objects belong to one pass each: no two techniques share a render target."""

from dataclasses import replace

import numpy as np

from hybrid.pipeline.analysis import build_graph, select_techniques
from hybrid.pipeline.frame import Frame
from hybrid.core.graph import Plan, execute, plan
from hybrid.scene.builtin import builtin_scene

MAPS = {"shadow_map": {"size": 512}, "pssm": {"size": 512, "splits": 1}, "lispsm": {"size": 512}}


def _visibilities(scene, techniques, renders_first=False):
    graph = build_graph(scene, techniques)
    the_plan = plan(list(graph.passes.values()), graph.requested)
    if renders_first:
        the_plan = Plan(steps=_renders_first(the_plan.steps), requested=the_plan.requested)
    run = execute(the_plan, Frame(scene), repeats=0)
    return {name: run.resources[f"{name}:sun.visibility"] for name in techniques}


def test_maps_of_the_same_size_rendered_before_any_lookup_do_not_overwrite_each_other(gl_ctx):
    scene = replace(builtin_scene("pillars").with_resolution(96, 72), techniques=tuple(MAPS))
    techniques = select_techniques(scene, MAPS)
    alone = {name: _visibilities(replace(scene, techniques=(name,)), {name: t})[name] for name, t in techniques.items()}
    # Every atlas is rendered before the first lookup: with render targets shared
    # by size, every lookup would read the last map rendered.
    together = _visibilities(scene, techniques, renders_first=True)
    assert not np.array_equal(alone["shadow_map"], alone["lispsm"])  # the maps differ, so sharing would show
    for name in MAPS:
        np.testing.assert_array_equal(together[name], alone[name], err_msg=name)


def _renders_first(steps):
    """The same steps with every map's fit and render moved to where the first fit was (still a valid order)."""
    kind = [step.pass_.name.rpartition(".")[2] for step in steps]
    moved = [s for s, k in zip(steps, kind) if k == "fit"] + [s for s, k in zip(steps, kind) if k == "render"]
    rest = [s for s, k in zip(steps, kind) if k not in ("fit", "render")]
    at = kind.index("fit")
    return rest[:at] + moved + rest[at:]
