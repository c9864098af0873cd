"""The metric catalogue: every metric a result writes is declared, everything declared is written, docs/design.md lists it.

One small analysis per scene (48x36, no timed repeats, a coarse sampled
truth, coarse scene volumes) covers every result kind and every registered
technique, where its metrics appear: hard shadows on sphere-over-plane and
pillars, a point light's cube map and paraboloids, AO in the corner room,
soft shadows under an area light, translucent panes, a camera path's
flicker.
"""

from dataclasses import replace
from pathlib import Path

import pytest

from hybrid.core import metrics
from hybrid.core.metrics import LOWER, Metric, UndeclaredMetric, declare, find, lookup
from hybrid.core.results import EFFECTS, HEADLINE_METRICS

DESIGN = Path(__file__).resolve().parents[1] / "docs" / "design.md"
COARSE = {"grid": 16}  # the distance field and voxels at 16 cells: seconds, not a minute
RUNS = {
    "sphere-over-plane": {"shadow_map": {}, "pssm": {}, "lispsm": {}, "shadow_volume": {}, "df_shadow": COARSE},
    "pillars": {"shadow_map": {}, "shadow_volume": {}},
    "point-room": {"cube_map": {}, "dual_paraboloid": {}, "shadow_volume": {}},
    "corner-room": {"ssao": {}, "hbao": {}, "gtao": {}, "df_ao": COARSE, "voxel_ao": COARSE},
    "spheres-under-area-light": {"pcf_soft": {}, "pcss": {}, "rt_soft": {}, "df_shadow": COARSE},
    "translucent-panes": {"opacity_shadow_map": {}, "deep_shadow_map": {}},
    "long-field-walk": {"pssm": {}, "shadow_map": {}},
}


@pytest.fixture(scope="module")
def documents(gl_ctx):
    """{scene: its metrics.json document}, one analysis per scene of :data:`RUNS`."""
    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene
    from hybrid.truth.ambient_occlusion import TruthSampling

    settings = Settings(seed=0, ao_truth=TruthSampling(tolerance=0.2, min_samples=16, max_samples=32))
    out = {}
    for name, techniques in RUNS.items():
        scene = replace(builtin_scene(name).with_resolution(48, 36), techniques=tuple(techniques))
        out[name] = analyze(scene, select_techniques(scene, techniques), settings=settings, repeats=0).document
    return out


def _written(documents):
    """{metric: a 'scene/result' that writes it}."""
    return {name: f"{scene}/{key}" for scene, document in documents.items() for key, result in document["results"].items() for name in result["metrics"]}


def test_the_runs_cover_every_result_kind_and_every_registered_technique(documents):
    from hybrid.techniques import registered

    results = [result for document in documents.values() for result in document["results"].values()]
    assert {result["effect"] for result in results if result["role"] == "technique"} == set(EFFECTS)
    assert {technique for techniques in RUNS.values() for technique in techniques} == {cls.name for cls in registered()}
    assert any("flicker_total" in result["metrics"] for result in results)  # the camera path ran


def test_every_metric_a_result_writes_is_declared(documents):
    undeclared = {name: where for name, where in _written(documents).items() if find(name) is None}
    assert not undeclared, f"metrics written but not in hybrid.core.metrics: {undeclared}"


def test_every_declared_metric_is_written_by_some_result(documents):
    written = set(_written(documents))
    stale = [name for name in metrics.CATALOGUE if name not in written]
    assert not stale, f"declared in hybrid.core.metrics but written by no run: {stale}"


def test_derived_keys_take_their_metrics_unit_and_family():
    interval = lookup("rmse_penumbra_interval")
    assert (interval.unit, interval.root, interval.region) == (lookup("rmse").unit, "rmse", lookup("rmse_penumbra").region)
    assert lookup("mae_umbra_more_samples").root == "mae"
    assert lookup("truth.ao.cosine.stderr_rms").root == "stderr_rms" and "truth.ao.cosine" in lookup("truth.ao.cosine.stderr_rms").region


@pytest.mark.parametrize("name", ["mae_of_the_moon", "misclassifed", "shininess_interval", "truth.ao.cosine.rays", "stderr_rms.truth.ao"])
def test_a_made_up_metric_is_refused_by_name(name):
    assert find(name) is None
    with pytest.raises(UndeclaredMetric, match=f"'{name}' is not in the metric catalogue"):
        lookup(name)


def test_a_name_declared_again_must_mean_the_same_metric():
    declare(lookup("mae"))  # the same metric: nothing changes
    with pytest.raises(ValueError, match="declared twice"):
        declare(replace(lookup("mae"), unit="furlongs"))
    with pytest.raises(ValueError, match="better"):
        Metric("speed", "m/s", "faster", "everywhere", "how fast")


def test_every_headline_and_summary_column_is_declared_and_a_headline_is_lower_better():
    from hybrid.report.ranking import DETAILS, HEADLINES

    assert all(lookup(metric).better == LOWER for metric in HEADLINE_METRICS.values())
    assert all(lookup(metric).better == LOWER for metric, _ in HEADLINES.values())  # the summary ranks ascending
    assert all(lookup(name) for columns in DETAILS.values() for name in columns)


def test_one_region_suffix_has_one_meaning():
    regions = metrics.family_regions()
    assert regions["_umbra"] == lookup("mae_umbra").region == lookup("flip_umbra").region


def test_design_md_lists_the_catalogue_as_generated():
    from hybrid.report.units import splice

    text = DESIGN.read_text(encoding="utf-8")
    assert splice(text) == text, "docs/design.md's metric catalogue is stale: .venv/bin/python -m hybrid.report.units docs/design.md"
    missing = [name for name in metrics.CATALOGUE if f"`{name}`" not in text]
    assert not missing, missing
