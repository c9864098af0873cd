"""Regression checks against ray-traced truth: metrics a change must not move, held by ``hybrid regress``.

A baseline file (TOML) lists checks; each names a scene, a producer (a
built-in technique with options, or buffers of an external renderer), the
result it writes, and bounds on its metrics::

    [[check]]
    scene = "sphere-over-plane"          # a built-in scene or a scene file (relative to the baseline)
    resolution = [128, 96]               # optional: the scene's own
    technique = "shadow_map"             # or a user's file, "my_shadows.glsl"; or [check.external] name, visibility, ao, ao_definition
    options = {size = 1024}              # the technique's options
    result = "shadow_map:sun"            # optional where the producer writes one result
    [check.metrics]
    misclassified = {max = 0.002}                          # an upper bound
    edge_aliasing = {value = 0.0011, tolerance = 0.0003}   # a stored value (``--update`` rewrites it)

A metric against an exact truth (hard shadows) is compared as it is. A
metric against a sampled truth (AO: one with a ``<metric>_interval``) is a
statistical test, so that the truth's noise neither hides a regression nor
invents one: a bound fails only where the metric's interval, widened for
the number of such tests in the file (Bonferroni: a one-sided level of
0.05 / m each), lies wholly outside it; a bound inside the interval holds
"within the truth's noise", and the line says how many times more truth
rays would decide it. The family-wise false-alarm rate is then at most 5%.
The regions a sampled truth's metrics are taken over (``_occluded``,
``_penumbra``) come from a pilot of a fixed seed, the same for every truth
seed, so they are fixed sets of pixels too:
``benchmarks/regress_false_alarms.py`` measured at most 1 alarm in 100
truth seeds for each metric of tests/regression/builtins.toml at a bound
equal to its value (``rmse_occluded`` 14 in 100 when the pilot followed the
truth seed), 1 in 100 family-wise.
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..core import names
from ..core.errors import HybridError, unreadable
from ..report.ranking import more_samples_advice

ALPHA = 0.05


@dataclass
class Outcome:
    """One metric of one check: its value now, the bound, and whether it held."""

    check: str
    metric: str
    value: object
    bound: str
    held: bool
    note: str = ""


@dataclass
class CheckRun:
    """One check's analysis: its label, result key, metrics and the analysis itself (for writing a report)."""

    label: str
    key: str
    metrics: dict
    analysis: object
    spec: dict = field(repr=False, default_factory=dict)


def load_baseline(path):
    """The baseline as a tomlkit document (comments kept for ``--update``); one line on any problem."""
    import tomlkit

    path = Path(path)
    if not path.is_file():
        raise HybridError(f"{path}: no such baseline file")
    try:
        document = tomlkit.parse(path.read_text())
    except (tomlkit.exceptions.ParseError, UnicodeDecodeError) as err:
        raise HybridError(f"{path}: not valid TOML: {err}") from None
    except OSError as err:
        raise HybridError(unreadable(path, err)) from None
    checks = document.get("check")
    if not checks:
        raise HybridError(f"{path}: no [[check]] tables")
    for index, check in enumerate(checks):
        where = f"{path}: check[{index}]"
        unknown = set(check) - {"scene", "resolution", "technique", "options", "external", "result", "metrics", "truth", "seed"}
        if unknown:
            raise HybridError(f"{where}: unknown key '{sorted(unknown)[0]}'")
        if "scene" not in check or ("technique" in check) == ("external" in check):
            raise HybridError(f"{where}: give scene, and exactly one of technique or external")
        if not check.get("metrics"):
            raise HybridError(f"{where}: no [check.metrics] bounds")
        for metric, bound in check["metrics"].items():
            if not isinstance(bound, dict) or not (set(bound) == {"max"} or set(bound) == {"value", "tolerance"}):
                raise HybridError(f"{where}.metrics.{metric}: give {{max = X}} or {{value = X, tolerance = T}}")
            for key, number in bound.items():  # a text or NaN bound would fail every run, or none
                if isinstance(number, bool) or not isinstance(number, int | float) or not math.isfinite(number) or (key == "tolerance" and number < 0):
                    raise HybridError(f"{where}.metrics.{metric}.{key}: {number!r} is not a finite number" + (" of 0 or more" if key == "tolerance" else ""))
    return document


def run_checks(document, base_dir, *, on_check=None, baseline="baseline"):
    """Analyse every check (checks of one scene share its G-buffer and truth); a :class:`CheckRun` each.

    A check that cannot run is one line naming ``baseline`` and the check:
    its settings are keys of the baseline, so the line names no option of
    a command (a check's resolution is no ``--resolution``: regress has none).
    """
    shared = {}
    runs = []
    for index, check in enumerate(document["check"]):
        try:
            runs.append(_run_check(index, check, base_dir, shared, on_check))
        except HybridError as err:
            raise HybridError(f"{baseline}: check[{index}]: {err}") from None
    return runs


def _run_check(index, check, base_dir, shared, on_check):
    """The :class:`CheckRun` of ``check``, the ``index``-th; ``shared`` holds the frames and reuse caches of the scenes checked so far."""
    from ..scene.source import load_scene
    from .analysis import analyze
    from .frame import Frame

    source = _scene_source(check["scene"], base_dir)
    resolution = tuple(check["resolution"]) if "resolution" in check else None  # (W, H), checked where the scene is sized
    scene = load_scene(source, resolution)
    settings = _settings(check, scene)
    key = (source, resolution, settings)
    if key not in shared:
        shared[key] = (Frame(scene, seed=settings.seed), {})
    frame, reuse = shared[key]
    producers = _producers(check, scene, base_dir)
    label = f"{index}:{check['scene']}/{next(iter(producers))}"
    if on_check is not None:
        on_check(label)
    analysis = analyze(replace(scene, techniques=tuple(producers)), producers, settings=settings, repeats=0, frame=frame, reuse=reuse)
    result = _result_key(check, producers, analysis.document["results"], label)
    return CheckRun(label, result, analysis.document["results"][result]["metrics"], analysis, dict(check))


def evaluate(runs):
    """Every metric bound of every run, as :class:`Outcome` rows; noisy metrics tested at the corrected level."""
    noisy_tests = sum(1 for run in runs for metric in run.spec["metrics"] if f"{metric}_interval" in run.metrics)
    z = _normal_quantile(1.0 - ALPHA / max(noisy_tests, 1))
    outcomes = []
    for run in runs:
        for metric, bound in run.spec["metrics"].items():
            if metric not in run.metrics:
                raise HybridError(f"{run.label}: {run.key} has no metric '{metric}' (it has: {', '.join(sorted(run.metrics))})")
            outcomes.append(_judge(run, metric, dict(bound), z))
    return outcomes


def _judge(run, metric, bound, z):
    value = run.metrics[metric]
    low, high = _interval(run.metrics, metric, z)
    if "max" in bound:
        text, limit_low, limit_high = f"<= {bound['max']:g}", -math.inf, float(bound["max"])
    else:
        centre, tolerance = float(bound["value"]), float(bound["tolerance"])
        text, limit_low, limit_high = f"{centre:g} +- {tolerance:g}", centre - tolerance, centre + tolerance
    if low is None:  # an exact truth: the value itself
        held = isinstance(value, (int, float)) and limit_low <= value <= limit_high
        return Outcome(run.label, metric, value, text, held)
    regressed = low > limit_high or high < limit_low
    inside = limit_low <= low and high <= limit_high
    note = "" if regressed or inside else "within the truth's noise" + _more(run.metrics, metric)
    return Outcome(run.label, metric, value, text, not regressed, note)


def _interval(metrics, metric, z):
    """(low, high) at the level ``z`` from the metric's 95% interval; (None, None) for a metric of an exact truth."""
    interval = metrics.get(f"{metric}_interval")
    if interval is None:
        return None, None
    low, high = interval
    value = metrics[metric] if isinstance(metrics[metric], (int, float)) else (low + high) / 2
    scale = z / 1.959964
    return value - (value - low) * scale, value + (high - value) * scale


def _more(metrics, metric):
    return more_samples_advice(metrics.get(f"{metric}_more_samples"))


def update(document, runs):
    """Set every stored ``value`` to the value measured now; returns the document."""
    for check, run in zip(document["check"], runs):
        for metric, bound in check["metrics"].items():
            if "value" in bound and isinstance(run.metrics[metric], (int, float)):
                bound["value"] = float(run.metrics[metric])
    return document


def _scene_source(scene, base_dir):
    path = Path(base_dir) / scene
    return str(path) if path.suffix == ".toml" else scene


def _settings(check, scene):
    """The check's settings: its scene's ``[truth]``, then the check's own ``truth`` table."""
    from .analysis import Settings

    return Settings.for_scene(scene, seed=int(check.get("seed", 0)), truth=dict(check.get("truth", {})))


def _producers(check, scene, base_dir):
    from .analysis import select_techniques

    if "technique" in check:
        name = str(check["technique"])
        if name.endswith(".glsl"):  # a user's shader file, relative to the baseline
            from ..techniques import resolve

            name = resolve([str(Path(base_dir) / name)])[0]
        return select_techniques(replace(scene, techniques=(name,)), {name: dict(check.get("options", {}))})
    return {check["external"].get("name", "external"): _external(dict(check["external"]), scene, base_dir)}


def _external(spec, scene, base_dir):
    from ..external.buffers import read_buffer
    from ..external.producer import ExternalProducer
    from ..core.results import Definition

    shape = (scene.camera.height, scene.camera.width)

    def buffer(text):
        return str(Path(base_dir) / text), read_buffer(str(Path(base_dir) / text), shape)

    visibility = {light: buffer(text) for light, text in dict(spec.get("visibility", {})).items()}
    ao = None
    if "ao" in spec:
        try:
            definition = Definition.parse(str(spec.get("ao_definition", "uniform,none")), scene.ao_radius)
        except ValueError as err:
            raise HybridError(f"external.ao_definition {err}") from None
        ao = (*buffer(spec["ao"]), definition)
    return ExternalProducer(spec.get("name", "external"), visibility, ao)


def _result_key(check, producers, results, label):
    if "result" in check:
        if check["result"] not in results:
            raise HybridError(f"{label}: no result '{check['result']}' (results: {', '.join(results)})")
        return str(check["result"])
    name = next(iter(producers))
    compared = ("misclassified", "mae")  # results a comparison wrote (not a shared pass's cost)
    own = [key for key, entry in results.items() if names.parse(key).subject == name and any(m in entry["metrics"] for m in compared)]
    if len(own) != 1:
        raise HybridError(f"{label}: {name} writes {len(own)} results ({', '.join(own)}); name one with result = ...")
    return own[0]


def _normal_quantile(p):
    from statistics import NormalDist

    return NormalDist().inv_cdf(p)
