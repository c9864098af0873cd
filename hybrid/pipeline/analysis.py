"""One analysis: the producers' passes, the comparison of each result, the truths; run what is needed.

:class:`GraphBuilder` collects the candidate passes of an analysis: the
scene's own (G-buffer, primary check, each light's receivers), every
technique's raster passes, and for each result a technique declares
(:mod:`hybrid.core.results`) the comparison registered for its kind
(:mod:`hybrid.compare`). The truths belong to the builder, one per light and
one per AO definition, sampled as :class:`Settings` says; a comparison asks
for them by light or definition, never by pass name. The planner then keeps
only the passes the requested layers need.
"""

from dataclasses import dataclass, field

import numpy as np

from .. import __version__
from ..core import names
from ..compare import comparison_for, request_truths
from ..compare.error_classes import DEFAULT_EDGE_WIDTH
from ..core.errors import HybridError
from ..raster.gbuffer import GBufferPass
from ..scene.empty_view import why_no_receivers
from ..core.results import AMBIENT_OCCLUSION, DEFAULT_AO_RADIUS, HARD_SHADOWS, SOFT_SHADOWS, TRANSLUCENT_SHADOWS
from ..techniques import TECHNIQUES, registered
from ..truth.ambient_occlusion import AOTruthPass, TruthSampling
from ..truth.hard_shadow import HardShadowTruthPass
from ..truth.displaced import DisplacedTruthPass
from ..truth.occluder import OccluderPass
from ..truth.thickness import OccluderThicknessPass
from ..truth.primary import PrimaryVisibilityPass
from ..truth.soft_shadow import SoftShadowTruthPass
from ..truth.transmittance import TransmittanceTruthPass
from ..truth.receivers import ReceiversPass
from .frame import Frame
from ..core.graph import PlanError, execute, plan

TRUTH_ONLY = "truth"  # -t truth: trace the truths, render no technique
SCENE_OUTPUTS = (names.POSITION, names.NORMAL, names.DEPTH, names.COVERAGE, names.PRIMARY_AGREEMENT)


@dataclass(frozen=True)
class Settings:
    """Analysis-wide settings: every comparison and truth of one analysis uses these."""

    edge_width: int = DEFAULT_EDGE_WIDTH
    seed: int = 0
    ao_truth: TruthSampling = field(default_factory=TruthSampling)

    @classmethod
    def for_scene(cls, scene, *, edge_width=DEFAULT_EDGE_WIDTH, seed=0, truth=None):
        """The settings of an analysis of ``scene``: its ``[truth]`` table, then ``truth`` over it.

        The one place settings are built: the API, the CLI, regression checks
        and :mod:`hybrid.testing` all come here, so a scene's ``[truth]`` is
        honoured everywhere. ``truth`` is None, typed values ``{option: value}``
        (the CLI parses its texts into these once), or a whole
        :class:`TruthSampling`; either way :meth:`TruthSampling.from_values`
        checks them, the scene's table first, so an error says whose it is.
        """
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise HybridError(f"seed {seed}: a seed is a whole number, 0 or more", fields=("seed",))
        if isinstance(truth, TruthSampling):
            return cls(edge_width=edge_width, seed=seed, ao_truth=truth)
        try:
            base = TruthSampling.from_values(scene.truth)
        except ValueError as err:
            raise HybridError(f"{scene.name}: [truth] {err}") from None
        try:
            sampling = TruthSampling.from_values(truth, base=base)
        except ValueError as err:
            raise HybridError(f"truth {err}", fields=("truth",)) from None
        return cls(edge_width=edge_width, seed=seed, ao_truth=sampling)

    @property
    def truth_seed(self):
        """The seed of the sampled truths: the truth sampling's own, else the analysis seed."""
        return self.ao_truth.seed if self.ao_truth.seed >= 0 else self.seed


@dataclass
class Analysis:
    """What a report is made of: the metrics.json document and the image layers."""

    document: dict
    layers: dict


def select_techniques(scene, overrides=None):
    """Technique instances for a scene, with option overrides {name: {key: value}}.

    The scene's ``techniques`` if it names them; otherwise every registered
    technique of an effect the scene calls for (``scene.effects``) that
    supports one of its lights. ``techniques = ("truth",)`` selects none: a
    truth-only run. Options are the scene file's (``scene.options``), each
    replaced where ``overrides`` (``--set``) gives it too; an AO technique's
    radius is the scene's ``ao_radius`` where neither names one.
    """
    given = overrides or {}
    overrides = {name: {**scene.options.get(name, {}), **given.get(name, {})} for name in {*scene.options, *given}}
    ao_radius = {"radius": scene.ao_radius} if scene.ao_radius != DEFAULT_AO_RADIUS else {}  # the scene's, where no option names one
    if scene.techniques == (TRUTH_ONLY,):
        return {}
    registry = {cls.name: cls for cls in registered()}
    names_ = scene.techniques or tuple(cls.name for cls in registry.values() if cls.effect in scene.effects)
    unknown = [n for n in list(names_) + list(overrides) if n not in TECHNIQUES]
    if unknown:
        raise HybridError(f"{scene.name}: unknown technique '{unknown[0]}' (known: {', '.join(registry)})")
    chosen = {}
    for name in names_:
        cls = TECHNIQUES[name]
        if not any(cls.supports(light) for light in scene.lights):
            if scene.techniques:
                kinds = ", ".join(cls.light_kinds)
                raise HybridError(f"{scene.name}: technique '{name}' supports {kinds} lights and the scene has none")
            continue
        scaled = ao_radius if cls.effect == AMBIENT_OCCLUSION and "radius" in cls.option_names() else {}
        try:
            chosen[name] = cls.with_options(**{**scaled, **overrides.get(name, {})})
        except (KeyError, TypeError, ValueError) as err:
            raise HybridError(f"{name}: {err}") from None
    return chosen


class GraphBuilder:
    """The candidate passes and requested layers of one analysis, and the truths it owns.

    Comparisons (:mod:`hybrid.compare`) receive the builder: they :meth:`add`
    passes, :meth:`request` layers, add shared passes :meth:`once`, and ask
    for truths with :meth:`truth_visibility`, :meth:`truth_occluder`, :meth:`truth_occluder_thickness`, :meth:`truth_displaced`, :meth:`truth_transmittance` and :meth:`ao_truth`.
    """

    def __init__(self, scene, settings, results):
        self.scene, self.settings, self.results = scene, settings, tuple(results)
        self.passes = {}
        self.requested = list(SCENE_OUTPUTS)
        self.measured = []  # resources planned for their passes' metrics, not written as layers
        self.effects = {}  # pass name -> the effect it serves (shown by `hybrid plan`)
        self._once = set()
        self._truths = {}  # light name -> its truth's visibility resource
        self._ao_truth = None  # the one AO truth pass, once a definition is asked for
        for pass_ in (GBufferPass(), PrimaryVisibilityPass(), *(ReceiversPass(light) for light in scene.lights)):
            self.add(pass_, effect="scene")

    def add(self, pass_, effect=None):
        if pass_.name in self.passes:
            if pass_.shared and self.passes[pass_.name].shared:
                return  # one scene approximation, read by several techniques
            raise PlanError(f"two passes are both called '{pass_.name}'")
        self.passes[pass_.name] = pass_
        if effect is not None:
            self.effects[pass_.name] = effect

    def close(self):
        """Add the AO truth pass, now that every definition it traces is known (its name names them)."""
        truth = self._ao_truth
        if truth is not None and truth.name not in self.passes:
            self.add(truth, effect=AMBIENT_OCCLUSION)

    def request(self, *resources):
        self.requested += [name for name in resources if name not in self.requested]

    def measure(self, *resources):
        """Plan the passes of ``resources`` for the metrics they report; the resources themselves are not layers of the report."""
        self.measured += [name for name in resources if name not in self.measured]

    def once(self, key, make):
        """Add the passes ``make()`` returns, the first time ``key`` is asked for."""
        if key not in self._once:
            self._once.add(key)
            for pass_ in make():
                self.add(pass_)

    def truth_visibility(self, light):
        """The resource of ``light``'s ray-traced visibility, its pass added on first use.

        Binary for a point-like light; for an area light its visible fraction,
        with error bars and irradiance beside it (``truth:<light>.stderr``, ...),
        sampled as the AO truth is.
        """
        if light.name not in self._truths:
            if light.kind == "area":
                self.add(SoftShadowTruthPass(light, self.settings.ao_truth, self.settings.truth_seed), effect=SOFT_SHADOWS)
            else:
                self.add(HardShadowTruthPass(light), effect=HARD_SHADOWS)
            self._truths[light.name] = names.truth_visibility(light.name)
        return self._truths[light.name]

    def truth_occluder(self, light):
        """The resources (occluder_distance, occluder) of a point-like ``light``'s first occluders, its pass added on first use."""
        return self._truth(OccluderPass(light), HARD_SHADOWS)

    def truth_occluder_thickness(self, light):
        """The resource of a point-like ``light``'s first occluders' local thickness where each shadow ray crosses one, its pass added on first use."""
        return self._truth(OccluderThicknessPass(light), HARD_SHADOWS)[0]

    def truth_displaced(self, light):
        """The resource of a point-like ``light``'s truth from receivers moved by bias offsets, its pass added on first use."""
        return self._truth(DisplacedTruthPass(light), HARD_SHADOWS)[0]

    def truth_transmittance(self, light):
        """The resource of a point-like ``light``'s ray-traced transmittance through the translucent casters, its pass added on first use."""
        return self._truth(TransmittanceTruthPass(light), TRANSLUCENT_SHADOWS)[0]

    def _truth(self, truth, effect):
        """``truth``'s outputs, the pass added unless one of its name already is."""
        if truth.name not in self.passes:
            self.add(truth, effect=effect)
        return truth.outputs

    def ao_truth(self, definition):
        """The resources (ao, stderr, spread, samples, selection) of the AO truth of ``definition``.

        Every definition is traced by the one AO truth pass, from one set of
        rays; it is added on the first definition asked for.
        """
        if self._ao_truth is None:
            self._ao_truth = AOTruthPass(self.settings.ao_truth, self.settings.truth_seed)
        return self._ao_truth.add(definition)


def build_graph(scene, techniques, settings=Settings()):
    """The :class:`GraphBuilder` of ``scene`` with ``techniques`` and the comparison of each of their results."""
    results = [result for technique in techniques.values() for result in technique.results(scene)]
    graph = GraphBuilder(scene, settings, results)
    for technique in techniques.values():
        for pass_ in technique.passes(scene, settings):
            graph.add(pass_, effect=technique.effect)
        graph.request(*technique.outputs(scene))
    for result in results:
        before = set(graph.passes)
        comparison_for(result)(result, graph)
        for name in set(graph.passes) - before:
            graph.effects.setdefault(name, result.effect)
    if not techniques:  # a truth-only run: the truths of the scene's effects
        for effect in scene.effects:
            before = set(graph.passes)
            request_truths(effect, graph)
            for name in set(graph.passes) - before:
                graph.effects.setdefault(name, effect)
    graph.close()
    return graph


def analyze(scene, techniques, *, settings=Settings(), repeats=3, on_step=None, frame=None, reuse=None):
    """Run the analysis of ``scene`` and return its :class:`Analysis`.

    A sweep passes the same ``frame`` (GL objects, Embree scene) and ``reuse``
    dict to every configuration, so the truth and the G-buffer are computed once.
    """
    graph = build_graph(scene, techniques, settings)
    the_plan = plan(list(graph.passes.values()), [*graph.requested, *graph.measured])
    frame = frame or Frame(scene, seed=settings.seed)
    from numba.core import event  # here, not at import: numba costs about 0.3 s and only a truth's kernels need it

    compiled = []
    with event.install_timer("numba:compile", compiled.append):  # the truth's kernels compile on first use only (numba's cache)
        run = execute(the_plan, frame, repeats=repeats, on_step=on_step, reuse=reuse)
    document = {
        "scene": scene.name,
        "resolution": [scene.camera.width, scene.camera.height],
        "seed": settings.seed,
        "origin": [float(v) for v in scene.origin],  # positions (gbuffer.position) are relative to it: world = position + origin
        "camera": camera_matrices(scene),
        "notes": list(scene.notes),  # the defaults the scene took where its file said nothing (hybrid.scene.defaults)
        "derived": the_plan.derived(),  # settings the passes derived from the scene where no option gives them
        "size": float(np.linalg.norm(np.subtract(*reversed(scene.bounds())))),  # the bounding box's diagonal: what lengths are judged against
        "lights": [_light_entry(scene, light, run.resources) for light in scene.lights],
        "versions": _versions(frame),
        "results": _results(the_plan, run, techniques, graph),
        "compile_ms": 1e3 * sum(compiled),
    }
    layers = {name: np.asarray(run.resources[name]).astype(np.float32) for name in graph.requested}
    return Analysis(document=document, layers=layers)


def _light_entry(scene, light, resources):
    """A light as metrics.json lists it: its name and kind (so a report can say which a technique leaves unshadowed), and
    where the run found its receivers, their count, with the reason in words where there is none."""
    entry = {"name": light.name, "kind": light.kind}
    mask = resources.get(names.receivers(light.name))
    if mask is not None:
        entry["receivers"] = int(np.count_nonzero(mask))
        if entry["receivers"] == 0:
            gbuffer = (resources[name] for name in (names.POSITION, names.COVERAGE, names.NORMAL))
            entry["why_no_receivers"] = why_no_receivers(scene, light, *gbuffer)
    return entry


def camera_matrices(scene):
    """The camera's 4x4 matrices in the scene file's (world) coordinates, acting on column vectors: ``world_to_camera`` (the view) and ``world_to_ndc`` (projection @ view)."""
    to_local = np.eye(4)
    to_local[:3, 3] = -np.asarray(scene.origin, dtype=np.float64)  # world = local + origin
    view = scene.camera.view_matrix() @ to_local
    return {"world_to_camera": view.tolist(), "world_to_ndc": (scene.camera.projection_matrix() @ view).tolist()}


def _results(the_plan, run, techniques, graph):
    results = {}
    for step in the_plan.steps:
        pass_ = step.pass_
        if pass_.result is None:
            continue
        entry = results.setdefault(pass_.result, {"options": {}, "metrics": {}, "time_ms": None, **_role(pass_, graph)})
        technique = techniques.get(names.parse(pass_.result).subject)
        if technique is not None and not entry["options"]:
            entry["options"].update(technique.options_dict())
            if getattr(technique, "light_kinds", ()):  # so a report can say why a light has no result of it
                entry["light_kinds"] = list(technique.light_kinds)
        entry["metrics"].update(run.metrics[pass_.name])
        entry["options"].update(pass_.options())
        timing = run.timings[pass_.name]
        if pass_.accounting.is_cost:
            entry["time_ms"] = _add_cost(entry["time_ms"], timing)
        elif pass_.accounting.is_setup:
            entry["setup_ms"] = entry.get("setup_ms", 0.0) + timing.wall
    for entry in results.values():
        entry["time_ms"] = entry["time_ms"] or {"wall": 0.0, "cpu": 0.0, "gpu": None, "repeats": 0, "source": "no cost", "wall_min": 0.0, "wall_max": 0.0}
        if "setup_ms" in entry:
            entry["time_ms"]["setup"] = entry.pop("setup_ms")
        if "rays" in entry["metrics"] and entry["time_ms"]["wall"] > 0:
            entry["metrics"]["rays_per_s"] = entry["metrics"]["rays"] / (entry["time_ms"]["wall"] / 1e3)
    return results


def _role(pass_, graph):
    """What a result is (``technique``, ``truth`` or ``scene``: the G-buffer, a scene approximation) and the effect it serves."""
    produced = {result.key: result.effect for result in graph.results}
    if pass_.result in produced:
        return {"role": "technique", "effect": produced[pass_.result]}
    role = "truth" if names.is_truth(pass_.result) else "scene"
    return {"role": role, "effect": graph.effects.get(pass_.name)}


def _add_cost(total, timing):
    """Sum the cost of a result's passes; a GPU time only if every pass had a credible one.

    The spread is the sum of the passes' fastest and of their slowest
    repeats: the range the result's time would span if its passes' extremes
    came together, which bounds the spread of any one repeat's sum.
    """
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
        "wall_min": total["wall_min"] + timing.wall_min,
        "wall_max": total["wall_max"] + timing.wall_max,
    }


def _versions(frame):
    import embreex
    import moderngl

    from ..raster.gl import renderer_name

    return {
        "hybrid": __version__,
        "moderngl": moderngl.__version__,
        "embreex": getattr(embreex, "__version__", "unknown"),
        "numpy": np.__version__,
        "gl_renderer": renderer_name(frame.open_gl) if frame.open_gl is not None else None,
    }
