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
