"""The summary a user reads first: one ranked table per effect, a sentence that answers it, and the costs apart.

Each effect a scene calls for has one *headline* metric
(:data:`hybrid.core.results.HEADLINE_METRICS`, which a sweep charts first too),
lower being better: hard shadows the misclassified share of receivers, soft
shadows the RMSE in the penumbra, AO the RMSE on occluded pixels,
translucency the transmittance MAE, and a camera path's flicker its summed
flicker. :func:`rank` sorts the technique results of each effect by it, with
its 95% interval where the truth is sampled, and says in one sentence which
is best, which is the cheapest within :data:`CHEAPEST_FACTOR` of the best's
error, and which could not be ranked and why (an interval that reaches zero,
with how many more truth rays would resolve it up to
:data:`MORE_SAMPLES_CEILING`; an empty region, in the run's words: the
reason a light has no receivers, an AO radius against the scene's size). Results are told apart by the ``role`` and ``effect``
metrics.json gives each; the scene's and the truths' results are not ranked
but listed as :func:`costs`, with the first-use compilation of the truth's
kernels. The CLI's table and the HTML page both show what this module
decides.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from hybrid.core import names
from hybrid.report.units import is_d, is_fraction
from hybrid.core.results import AMBIENT_OCCLUSION, HARD_SHADOWS, HEADLINE_METRICS, SOFT_SHADOWS, TRANSLUCENT_SHADOWS

UNRESOLVED = "unresolved"  # hybrid.compare.noisy_truth's word: an interval that reaches zero
NO_RECEIVERS = "no receivers"  # hybrid.compare.error_classes' word: a share over no receiver
FLICKER = "flicker"  # not a result kind: the camera path's measure of hard shadows

#: effect -> (headline metric, what the table is titled); the order is the page's.
HEADLINES = {
    HARD_SHADOWS: (HEADLINE_METRICS[HARD_SHADOWS], "hard shadows"),
    SOFT_SHADOWS: (HEADLINE_METRICS[SOFT_SHADOWS], "soft shadows"),
    AMBIENT_OCCLUSION: (HEADLINE_METRICS[AMBIENT_OCCLUSION], "ambient occlusion"),
    TRANSLUCENT_SHADOWS: (HEADLINE_METRICS[TRANSLUCENT_SHADOWS], "translucent shadows"),
    FLICKER: ("flicker_total", "flicker along the camera path"),
}
#: Each effect's further columns, after the headline.
DETAILS = {
    HARD_SHADOWS: ("edge_aliasing", "bias_error", "d_median"),
    SOFT_SHADOWS: ("mae", "mae_penumbra"),
    AMBIENT_OCCLUSION: ("mae", "rmse"),
    TRANSLUCENT_SHADOWS: ("large_error",),
    FLICKER: ("flicker_max",),
}
#: Why a headline may have no value: the region it is taken over was empty (where the run did not say more: :func:`_why_empty`).
EMPTY_REGION = {
    "misclassified": "no receivers (the light reaches no pixel the camera sees)",
    "rmse_penumbra": "no penumbra: every receiver is fully lit or fully shadowed by the truth (a light small against its casters' heights, or no caster between it and the receivers)",
    "rmse_occluded": "no occluded pixel: the truth's AO is above 0.95 everywhere",
    "mae": "no receivers",
    "flicker_total": "no camera path",
}
#: A more-samples figure past this is no advice: the error is below what the truth can resolve at any budget worth running.
MORE_SAMPLES_CEILING = 100.0
#: "Cheapest" is the fastest result whose error is within this factor of the best's.
CHEAPEST_FACTOR = 2.0
TECHNIQUE, TRUTH, SCENE = "technique", "truth", "scene"


@dataclass(frozen=True)
class Ranked:
    """One result's line: its headline value (None where not ranked, and why), interval, details and time."""

    key: str
    value: float | None
    interval: tuple[float, float] | None
    details: dict
    wall_ms: float
    setup_ms: float | None
    why_not: str | None = None  # set where the result could not be ranked


@dataclass(frozen=True)
class EffectTable:
    """One effect's ranked results (best first; those not ranked last) and the sentence that answers it."""

    effect: str
    title: str
    metric: str
    details: tuple[str, ...]
    rows: list[Ranked]
    verdict: str

    @property
    def has_intervals(self) -> bool:
        """Whether any row has a 95% interval (a sampled truth's); an exact truth's table has no such column."""
        return any(row.interval is not None for row in self.rows)

    @property
    def columns(self) -> list[str]:
        """The headings of a row's :meth:`cells`: the headline, its interval where any row has one, the further metrics."""
        return [self.metric, *(["95% interval"] if self.has_intervals else []), *self.details]

    def cells(self, row: Ranked) -> list[str]:
        """``row``'s values as text under :attr:`columns` (the CLI's table and the page's show the same)."""
        value = format_value(self.metric, row.value) if row.value is not None else "not ranked"
        interval = [format_interval(self.metric, row.interval)] if self.has_intervals else []
        return [value, *interval, *(format_value(name, row.details[name]) if name in row.details else "" for name in self.details)]


@dataclass(frozen=True)
class Cost:
    """What a run spent outside the techniques: a scene pass, a truth, a scene approximation's build, compilation."""

    key: str
    what: str
    ms: float


def role(key: str, result: Mapping) -> str:
    """A result's role, from metrics.json (a document written before it had roles: by its name)."""
    if "role" in result:
        return result["role"]
    return TRUTH if key.startswith("truth") else SCENE if key.startswith(("gbuffer", "volume")) else TECHNIQUE


def rank(document: Mapping) -> list[EffectTable]:
    """One :class:`EffectTable` per effect some technique result of ``document`` belongs to, in :data:`HEADLINES`' order."""
    techniques = {key: result for key, result in document["results"].items() if role(key, result) == TECHNIQUE}
    tables = []
    for effect, (metric, title) in HEADLINES.items():
        members = {key: result for key, result in techniques.items() if _belongs(result, effect)}
        if members:
            rows = _ranked_rows(members, metric, DETAILS[effect], document)
            tables.append(EffectTable(effect, title, metric, DETAILS[effect], rows, verdict(rows, metric)))
    return tables


def _belongs(result: Mapping, effect: str) -> bool:
    if effect == FLICKER:
        return "flicker_total" in result["metrics"]
    return result.get("effect") == effect


def _ranked_rows(members: Mapping, metric: str, details: tuple[str, ...], document: Mapping) -> list[Ranked]:
    rows = [_row(key, result, metric, details, document) for key, result in members.items()]
    ranked = sorted((row for row in rows if row.value is not None), key=lambda row: (row.value, row.wall_ms))
    return ranked + [row for row in rows if row.value is None]


def _row(key: str, result: Mapping, metric: str, details: tuple[str, ...], document: Mapping) -> Ranked:
    metrics, time = result["metrics"], result["time_ms"]
    value, interval = metrics.get(metric), metrics.get(f"{metric}_interval")
    interval = tuple(interval) if interval is not None else None
    number = value if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) else None
    shown = {name: metrics[name] for name in details if name in metrics}
    why = None if number is not None else _why_not(key, result, metric, value, document)
    return Ranked(key, number, interval, shown, float(time.get("wall", 0.0)), time.get("setup"), why)


def _why_not(key: str, result: Mapping, metric: str, value, document: Mapping) -> str:
    metrics = result["metrics"]
    if value == UNRESOLVED:
        low, high = metrics.get(f"{metric}_interval", (0.0, float("nan")))
        return f"error below what the truth resolves: its 95% interval [{format_value(metric, low)}, {format_value(metric, high)}] reaches 0 (it may be the best){more_samples_advice(metrics.get(f'{metric}_more_samples'))}"
    if value is None or value == NO_RECEIVERS:
        return _why_empty(key, result, metric, document)
    return f"{metric} is {value!r}, not a number"


def more_samples_advice(more) -> str:
    """The clause that says how many more truth rays would resolve a metric; past :data:`MORE_SAMPLES_CEILING`, why none is given."""
    if not isinstance(more, int | float) or isinstance(more, bool) or not math.isfinite(more):
        return ""
    if more > MORE_SAMPLES_CEILING:
        return f"; no truth budget worth running resolves it (it would take over {MORE_SAMPLES_CEILING:g}x the rays): call it as good as the truth can tell"
    return f"; about {more:.3g}x the truth's rays would resolve it"


def _why_empty(key: str, result: Mapping, metric: str, document: Mapping) -> str:
    """Why the region of ``metric`` was empty for result ``key``, in the run's own terms where the document says them."""
    light = names.parse(key).light
    entry = next((each for each in document.get("lights", ()) if each["name"] == light), {})
    if "why_no_receivers" in entry:
        return f"no receivers: {entry['why_no_receivers']}"
    radius = result.get("options", {}).get("radius")
    size = document.get("size")
    if metric == "rmse_occluded" and isinstance(radius, int | float) and size:
        return (f"{EMPTY_REGION[metric]}: its AO radius {radius:g} is {radius / size:.2g} of the scene's size ({size:.3g}), "
                "below every gap that would occlude; a larger radius (the technique's, or the AO definition's) finds occluders")  # fmt: skip
    return EMPTY_REGION.get(metric, "its region is empty")


def verdict(rows: list[Ranked], metric: str) -> str:
    """The sentence under an effect's table: best, cheapest within :data:`CHEAPEST_FACTOR` of it, and what was not ranked."""
    ranked = [row for row in rows if row.value is not None]
    parts = []
    if len(ranked) == 1:
        only = ranked[0]
        parts.append(f"One result to rank: {only.key} ({metric} {format_value(metric, only.value)}{_interval_text(metric, only.interval)})")
    elif ranked:
        best = ranked[0]
        parts.append(f"Best: {best.key} ({metric} {format_value(metric, best.value)}{_interval_text(metric, best.interval)})")
        tied = [row.key for row in ranked[1:] if _overlaps(best.interval, row.interval)]
        if tied:
            parts.append(f"not separated from {', '.join(tied)} by their 95% intervals")
        within = [row for row in ranked if row.value <= CHEAPEST_FACTOR * best.value]
        cheapest = min(within, key=lambda row: row.wall_ms)
        if cheapest is best:
            parts.append(f"it is also the cheapest within {CHEAPEST_FACTOR:g}x of its error ({best.wall_ms:.1f} ms)")
        else:
            parts.append(f"cheapest within {CHEAPEST_FACTOR:g}x of its error: {cheapest.key} ({format_value(metric, cheapest.value)}, {cheapest.wall_ms:.1f} ms against {best.wall_ms:.1f} ms)")
    else:
        parts.append("No result could be ranked")
    sentence = "; ".join(parts) + "."
    unranked = [row for row in rows if row.value is None]
    if unranked:
        sentence += " Not ranked: " + "; ".join(f"{row.key}: {row.why_not}" for row in unranked) + "."
    return sentence


def _overlaps(a, b) -> bool:
    return a is not None and b is not None and a[1] >= b[0] and b[1] >= a[0]


def _interval_text(metric: str, interval) -> str:
    return "" if interval is None else f", 95% interval {format_interval(metric, interval)}"


def format_interval(metric: str, interval) -> str:
    """An interval as text, ``[low, high]`` in the metric's format; "" for none (an exact truth)."""
    return "" if interval is None else f"[{format_value(metric, interval[0])}, {format_value(metric, interval[1])}]"


def format_value(metric: str, value) -> str:
    """A summary value as text: a share (the metric catalogue's) in %, an error to 4 decimals, d to 3 digits."""
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
        return "—" if value is None else str(value)
    if is_fraction(metric):
        return f"{100.0 * value:.2f}%"
    if is_d(metric):
        return f"{value:.3g}"
    return f"{value:.4f}"


def costs(document: Mapping) -> list[Cost]:
    """What the run spent outside the techniques: the scene's and truths' passes, scene approximations' builds, first-use compilation."""
    out = []
    for key, result in document["results"].items():
        time, kind = result["time_ms"], role(key, result)
        if kind != TECHNIQUE and time.get("wall", 0.0) > 0:
            out.append(Cost(key, "ray-traced truth" if kind == TRUTH else "scene pass", float(time["wall"])))
        if kind != TECHNIQUE and time.get("setup"):  # a technique's own set-up is its cost, shown with it
            out.append(Cost(key, "scene approximation build, once", float(time["setup"])))
    compile_ms = document.get("compile_ms")
    if compile_ms:
        out.append(Cost("numba", "first-use compilation of the truth's kernels (cached for later runs)", float(compile_ms)))
    return out
