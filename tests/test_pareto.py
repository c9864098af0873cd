"""Pareto fronts on synthetic points: domination, ties and duplicates."""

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
