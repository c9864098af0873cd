"""Pareto fronts on synthetic points: domination, ties, duplicates, and which way the metric catalogue calls better."""

from hybrid.report.pareto import pareto_front


def test_dominated_points_are_dropped():
    errors, times = [0.5, 0.2, 0.3, 0.1], [1.0, 2.0, 3.0, 4.0]  # (0.3, 3) is beaten by (0.2, 2)
    assert pareto_front(errors, times) == [0, 1, 3]


def test_front_is_sorted_by_time():
    assert pareto_front([0.1, 0.5, 0.3], [9.0, 1.0, 4.0]) == [1, 2, 0]


def test_exact_duplicates_both_stay_on_the_front():
    assert pareto_front([0.2, 0.2, 0.5], [1.0, 1.0, 0.5]) == [2, 0, 1]


def test_equal_error_keeps_only_the_faster():
    assert pareto_front([0.2, 0.2], [1.0, 2.0]) == [0]


def test_equal_time_keeps_only_the_more_accurate():
    assert pareto_front([0.3, 0.1], [2.0, 2.0]) == [1]


def test_single_and_empty_inputs():
    assert pareto_front([0.4], [3.0]) == [0]
    assert pareto_front([], []) == []


def test_unresolved_and_masked_errors_are_left_off_the_front():
    from hybrid.report.pareto import fronts

    records = [
        {"result": "ssao", "metrics": {"mae": 0.1}, "time_ms": {"wall": 1.0}, "options": {}},
        {"result": "ssao", "metrics": {"mae": "unresolved"}, "time_ms": {"wall": 0.5}, "options": {}},
        {"result": "ssao", "metrics": {"mae": None}, "time_ms": {"wall": 0.2}, "options": {}},
    ]
    group, front = fronts(records, "mae")["ssao"]
    assert len(group) == 1 and front[0]["metrics"]["mae"] == 0.1


def _record(time, **metrics):
    return {"result": "shadow_map:sun", "options": {}, "metrics": metrics, "time_ms": {"wall": time, "wall_min": time * 0.9, "wall_max": time * 1.2}}


def test_a_metric_equal_to_another_on_every_configuration_gets_no_chart_of_its_own():
    from hybrid.report.pareto import coinciding

    hard = [_record(1.0, misclassified=0.1, mae=0.1, edge_aliasing=0.05), _record(2.0, misclassified=0.02, mae=0.02, edge_aliasing=0.02)]
    assert coinciding(hard, ["misclassified", "edge_aliasing", "mae"]) == {"misclassified": ["mae"], "edge_aliasing": []}


def test_metrics_that_differ_on_one_configuration_or_are_measured_on_others_keep_their_charts():
    from hybrid.report.pareto import coinciding

    ao = {"result": "ssao", "options": {}, "metrics": {"mae": 0.03}, "time_ms": {"wall": 1.0}}
    records = [_record(1.0, misclassified=0.1, mae=0.1), ao]
    assert coinciding(records, ["misclassified", "mae"]) == {"misclassified": [], "mae": []}
    assert coinciding([_record(1.0, a=0.1, b=0.1), _record(1.0, a=0.1, b=0.2)], ["a", "b"]) == {"a": [], "b": []}


def test_the_front_files_carry_each_configurations_fastest_and_slowest_repeat(tmp_path):
    import csv

    from hybrid.report.pareto import write_front_files

    write_front_files(tmp_path, [_record(10.0, mae=0.1)], ["mae"])
    (row,) = csv.DictReader((tmp_path / "pareto.csv").open())
    assert (float(row["time_min_ms"]), float(row["time_ms"]), float(row["time_max_ms"])) == (9.0, 10.0, 12.0)


def _soft(time, **metrics):
    return {"result": "pcss:disk", "technique": "pcss", "options": {}, "metrics": metrics, "time_ms": {"wall": time}}


def test_default_metrics_follow_the_effects_of_the_techniques_swept():
    from hybrid.pipeline.sweep import default_metrics

    hard = {**_record(1.0), "technique": "shadow_map"}
    ao = {"result": "ssao", "technique": "ssao", "options": {}, "metrics": {}, "time_ms": {"wall": 1.0}}
    assert default_metrics([_soft(1.0)]) == ["rmse_penumbra", "mae"]
    assert default_metrics([ao]) == ["rmse_occluded", "mae"]
    assert default_metrics([_soft(1.0), hard]) == ["misclassified", "edge_aliasing", "mae", "rmse_penumbra"]


def test_only_numbers_count_as_measured():
    from hybrid.report.pareto import measured_metrics

    records = [_soft(1.0, rmse_penumbra=0.1, mae="unresolved", flip=float("nan"), width=[0.1, None], masked=None)]
    assert measured_metrics(records) == ["rmse_penumbra"]


def test_a_metric_no_configuration_measured_gets_no_chart_file(tmp_path):
    import pytest

    from hybrid.report.pareto import plot_fronts

    with pytest.raises(ValueError, match="nothing to chart"):
        plot_fronts(tmp_path, [_soft(1.0, mae="unresolved")], "mae", renderer="test")
    assert not list(tmp_path.iterdir())


def test_unresolved_points_are_left_off_a_chart_and_counted_in_its_title(tmp_path, monkeypatch):
    from matplotlib.axes import Axes

    from hybrid.report.pareto import plot_fronts

    titles = []
    monkeypatch.setattr(Axes, "set_title", lambda self, text, **kw: titles.append(text))
    records = [_soft(1.0, mae=0.1), _soft(2.0, mae="unresolved"), _soft(3.0, mae=float("nan"))]
    assert plot_fronts(tmp_path, records, "mae", renderer="test") == "pareto_mae"
    assert (tmp_path / "pareto_mae.png").stat().st_size > 0 and "1 unresolved, not shown" in titles[0]


def test_charts_of_metrics_not_charted_now_are_removed(tmp_path):
    from hybrid.report.pareto import remove_other_charts

    for name in ("pareto_mae.png", "pareto_mae.svg", "pareto_misclassified.png", "pareto_misclassified.svg", "truth.png"):
        (tmp_path / name).write_text("")
    remove_other_charts(tmp_path, ["pareto_mae"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pareto_mae.png", "pareto_mae.svg", "truth.png"]


def test_a_front_keeps_what_the_metric_catalogue_calls_better():
    """SSIM is better higher, a mean error nearer zero: the front keeps those, not the lowest values."""
    from hybrid.report.pareto import fronts

    def record(metric, value, wall):
        return {"result": "pcss:disk", "metrics": {metric: value}, "time_ms": {"wall": wall}, "options": {}}

    ssim = [record("ssim", 0.9, 2.0), record("ssim", 0.5, 3.0), record("ssim", 0.7, 1.0)]
    assert [r["metrics"]["ssim"] for r in fronts(ssim, "ssim")["pcss:disk"][1]] == [0.7, 0.9]
    signed = [record("mean_error", -0.01, 2.0), record("mean_error", -0.2, 1.0), record("mean_error", 0.3, 1.5)]
    assert [r["metrics"]["mean_error"] for r in fronts(signed, "mean_error")["pcss:disk"][1]] == [-0.2, -0.01]
