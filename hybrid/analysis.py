"""One analysis: build the pass graph for a scene, run what is needed, gather results.

For every light and every technique that supports it the graph holds the
technique's passes, the light's truth pass, and the comparison passes; the
requested outputs are the layers and metrics a report shows, and the planner
keeps only the passes those need.
"""

from dataclasses import dataclass

import numpy as np

from . import __version__, gbuffer
from .error_classes import DEFAULT_EDGE_WIDTH
from .errors import HybridError
from .graph import execute, plan
from .frame import Frame
from .technique import TECHNIQUES, Settings, registered
from .techniques import load_all
from .truth import PrimaryVisibilityPass

load_all()


@dataclass
class Analysis:
    """What a report is made of: the metrics.json document and the image layers."""

    document: dict
    layers: dict


def select_techniques(scene, overrides=None):
    """Technique instances for a scene: those it names (or all), with option overrides {name: {key: value}}."""
    overrides = overrides or {}
    names = scene.techniques or tuple(cls.name for cls in registered())
    unknown = [n for n in list(names) + list(overrides) if n not in TECHNIQUES]
    if unknown:
        raise HybridError(f"{scene.name}: unknown technique '{unknown[0]}' (known: {', '.join(TECHNIQUES)})")
    chosen = {}
    for name in names:
        cls = TECHNIQUES[name]
        if not any(cls.supports(light) for light in scene.lights):
            if scene.techniques:
                kinds = ", ".join(cls.light_kinds)
                raise HybridError(f"{scene.name}: technique '{name}' supports {kinds} lights and the scene has none")
            continue
        try:
            chosen[name] = cls.with_options(**overrides.get(name, {}))
        except (KeyError, TypeError, ValueError) as err:
            raise HybridError(f"{name}: {err}") from None
    return chosen


def build_graph(scene, techniques, settings=Settings()):
    """All candidate passes and the requested outputs for ``scene``."""
    passes = {p.name: p for p in (gbuffer.GBufferPass(), PrimaryVisibilityPass())}
    requested = [gbuffer.POSITION, gbuffer.NORMAL, gbuffer.DEPTH, gbuffer.COVERAGE, "gbuffer.primary_agreement"]
    for technique in techniques.values():
        technique_passes, technique_requested = technique.graph(scene, settings)
        for pass_ in technique_passes:
            passes.setdefault(pass_.name, pass_)
        requested += [name for name in technique_requested if name not in requested]
    return list(passes.values()), requested


def analyze(scene, techniques, *, seed=0, edge_width=DEFAULT_EDGE_WIDTH, repeats=3, on_step=None, frame=None, reuse=None):
    """Run the analysis of ``scene`` and return its :class:`Analysis`.

    A sweep passes the same ``frame`` (GL objects, Embree scene) and ``reuse``
    dict to every configuration, so the truth and the G-buffer are computed once.
    """
    passes, requested = build_graph(scene, techniques, Settings(edge_width=edge_width, seed=seed))
    the_plan = plan(passes, requested)
    frame = frame or Frame(scene, seed=seed)
    run = execute(the_plan, frame, repeats=repeats, on_step=on_step, reuse=reuse)
    document = {
        "scene": scene.name,
        "resolution": [scene.camera.width, scene.camera.height],
        "seed": seed,
        "versions": _versions(frame),
        "results": _results(the_plan, run, techniques, repeats),
    }
    layers = {name: _layer(run.resources[name]) for name in requested}
    return Analysis(document=document, layers=layers)


def _results(the_plan, run, techniques, repeats):
    results = {}
    for step in the_plan.steps:
        pass_ = step.pass_
        if pass_.result is None:
            continue
        entry = results.setdefault(pass_.result, {"options": {}, "metrics": {}, "time_ms": None})
        technique = techniques.get(pass_.result.split(":")[0])
        if technique is not None and not entry["options"]:
            entry["options"].update(technique.options_dict())
        entry["metrics"].update(run.metrics[pass_.name])
        entry["options"].update(pass_.options())
        if pass_.counts_as_cost:
            entry["time_ms"] = _add_cost(entry["time_ms"], run.timings[pass_.name])
        if pass_.setup:
            entry["setup_ms"] = entry.get("setup_ms", 0.0) + run.timings[pass_.name].wall
    for entry in results.values():
        entry["time_ms"] = entry["time_ms"] or {"wall": 0.0, "cpu": 0.0, "gpu": None, "repeats": 0, "source": "no cost"}
        if "setup_ms" in entry:
            entry["time_ms"]["setup"] = entry.pop("setup_ms")
        if "rays" in entry["metrics"] and entry["time_ms"]["wall"] > 0:
            entry["metrics"]["rays_per_s"] = entry["metrics"]["rays"] / (entry["time_ms"]["wall"] / 1e3)
    return results


def _add_cost(total, timing):
    """Sum the cost of a result's passes; a GPU time only if every pass had a credible one."""
    if total is None:
        return timing.as_dict()
    gpu = None if total["gpu"] is None or timing.gpu is None else total["gpu"] + timing.gpu
    sources = total["source"] if timing.source == total["source"] else f"{total['source']}; {timing.source}"
    return {
        "wall": total["wall"] + timing.wall,
        "cpu": total["cpu"] + timing.cpu,
        "gpu": gpu,
        "repeats": min(total["repeats"], timing.repeats),
        "source": sources,
    }


def _layer(value):
    array = np.asarray(value)
    return array.astype(np.float32)


def _versions(frame):
    import embreex
    import moderngl

    from .gl import renderer_name

    return {
        "hybrid": __version__,
        "moderngl": moderngl.__version__,
        "embreex": getattr(embreex, "__version__", "unknown"),
        "numpy": np.__version__,
        "gl_renderer": renderer_name(frame.gl) if "gl" in frame.__dict__ else None,
    }
