"""The summary a user reads first (hybrid.report.ranking): one table per effect, ranked by its headline, a sentence that answers it."""

import pytest

from hybrid.report.ranking import CHEAPEST_FACTOR, costs, rank, verdict


def _result(effect, metrics, wall=1.0, role="technique", setup=None):
    time = {"wall": wall, "gpu": None}
    if setup is not None:
        time["setup"] = setup
    return {"role": role, "effect": effect, "options": {}, "metrics": metrics, "time_ms": time}


def _soft(rmse, low=None, high=None, wall=1.0, **more):
    metrics = {"rmse_penumbra": rmse, "mae": 0.01, **more}
    if low is not None:
        metrics["rmse_penumbra_interval"] = [low, high]
    return _result("soft_shadows", metrics, wall)


def _document(results):
    return {"scene": "s", "resolution": [4, 3], "results": results}


def test_each_effect_gets_its_own_table_ranked_by_its_headline_not_by_a_metric_that_hides_the_worst():
    """The case of issue 26: the worst soft shadow has the lowest overall MAE; the penumbra's RMSE ranks it last."""
    results = {
        "pcf_soft:disk": _soft(0.22, 0.21, 0.23, mae=0.007),
        "pcss:disk": _soft(0.08, 0.079, 0.081, mae=0.0028),
        "rt_soft:disk": _soft(0.05, 0.049, 0.051, mae=0.0016),
        "shadow_map:sun": _result("hard_shadows", {"misclassified": 0.02, "edge_aliasing": 0.015}),
        "gtao": _result("ambient_occlusion", {"rmse_occluded": 0.04, "rmse_occluded_interval": [0.03, 0.05]}),
    }
    tables = {table.effect: table for table in rank(_document(results))}
    assert list(tables) == ["hard_shadows", "soft_shadows", "ambient_occlusion"]
    assert [row.key for row in tables["soft_shadows"].rows] == ["rt_soft:disk", "pcss:disk", "pcf_soft:disk"]
    assert tables["soft_shadows"].verdict.startswith("Best: rt_soft:disk (rmse_penumbra 0.0500")
    assert [row.key for row in tables["hard_shadows"].rows] == ["shadow_map:sun"]
    assert "2.00%" in tables["hard_shadows"].verdict  # a share reads in %


def test_scene_and_truth_results_are_not_ranked_but_listed_as_costs_with_their_build_time():
    results = {
        "gtao": _result("ambient_occlusion", {"rmse_occluded": 0.04}),
        "gbuffer": _result("scene", {}, wall=2.0, role="scene"),
        "truth.ao": _result("ambient_occlusion", {"rays": 10}, wall=400.0, role="truth"),
        "volume.r96": _result("ambient_occlusion", {"memory_bytes": 1}, wall=0.0, role="scene", setup=12276.0),
    }
    document = {**_document(results), "compile_ms": 250.0}
    (table,) = rank(document)
    assert [row.key for row in table.rows] == ["gtao"]
    spent = {cost.key: cost.ms for cost in costs(document)}
    assert spent == {"gbuffer": 2.0, "truth.ao": 400.0, "volume.r96": 12276.0, "numba": 250.0}


def test_an_unresolved_or_unmeasured_headline_is_listed_last_with_the_reason_in_words():
    results = {
        "a:disk": _soft(0.05, 0.04, 0.06),
        "b:disk": _soft("unresolved", 0.0, 0.01, rmse_penumbra_more_samples=6.0),
        "c:disk": _soft(None),
    }
    table = rank(_document(results))[0]
    assert [row.key for row in table.rows] == ["a:disk", "b:disk", "c:disk"]
    assert table.rows[1].value is None and "reaches 0" in table.rows[1].why_not and "6x the truth's rays" in table.rows[1].why_not
    assert "no penumbra" in table.rows[2].why_not
    assert "Not ranked: b:disk" in table.verdict and "c:disk: no penumbra" in table.verdict


def test_the_verdict_names_the_cheapest_within_the_factor_and_a_tie_within_the_intervals():
    best = _soft(0.050, 0.045, 0.055, wall=9.0)
    tied = _soft(0.052, 0.050, 0.060, wall=5.0)  # overlaps the best's interval
    cheap = _soft(0.050 * CHEAPEST_FACTOR * 0.99, 0.098, 0.1, wall=1.0)  # just within the factor, fastest
    slow_far = _soft(0.5, 0.49, 0.51, wall=0.1)  # faster still but far worse: not "within"
    table = rank(_document({"best:l": best, "tied:l": tied, "cheap:l": cheap, "far:l": slow_far}))[0]
    assert [row.key for row in table.rows] == ["best:l", "tied:l", "cheap:l", "far:l"]
    assert "not separated from tied:l" in table.verdict
    assert f"cheapest within {CHEAPEST_FACTOR:g}x of its error: cheap:l" in table.verdict


def test_the_best_that_is_also_the_cheapest_is_said_so():
    table = rank(_document({"a:l": _soft(0.01, 0.009, 0.011, wall=1.0), "b:l": _soft(0.015, 0.014, 0.016, wall=3.0)}))[0]
    assert "it is also the cheapest" in table.verdict


def test_no_ranked_result_is_said_in_words():
    assert verdict([], "rmse_penumbra").startswith("No result could be ranked")


@pytest.mark.parametrize("flicker", [0.3, 0.1])
def test_a_camera_paths_flicker_is_its_own_table(flicker):
    results = {
        "shadow_map:sun": _result("hard_shadows", {"misclassified": 0.02, "flicker_total": flicker}),
        "pssm:sun": _result("hard_shadows", {"misclassified": 0.01, "flicker_total": 0.2}),
    }
    tables = {table.effect: table for table in rank(_document(results))}
    order = [row.key for row in tables["flicker"].rows]
    assert order == (["pssm:sun", "shadow_map:sun"] if flicker > 0.2 else ["shadow_map:sun", "pssm:sun"])


def test_a_single_result_is_not_called_the_best_of_one():
    table = rank(_document({"a:l": _soft(0.01, 0.009, 0.011)}))[0]
    assert table.verdict.startswith("One result to rank: a:l (rmse_penumbra 0.0100") and "cheapest" not in table.verdict
