"""The recommender picks the cheapest configuration within the budget, or names the closest."""

from hybrid.report.recommend import recommend


def record(name, error, wall):
    return {"result": name, "options": {}, "metrics": {"edge_aliasing": error}, "time_ms": {"wall": wall}}


RECORDS = [record("a", 0.02, 1.0), record("b", 0.008, 5.0), record("c", 0.005, 3.0), record("d", 0.001, 20.0)]


def test_cheapest_within_the_budget_wins():
    best, _ = recommend(RECORDS, "edge_aliasing", 0.01)
    assert best["result"] == "c"  # b also qualifies but costs more


def test_nothing_within_budget_names_the_closest():
    best, closest = recommend(RECORDS, "edge_aliasing", 0.0001)
    assert best is None and closest["result"] == "d"


def test_records_without_the_metric_are_ignored():
    best, closest = recommend([{"result": "x", "options": {}, "metrics": {}, "time_ms": {"wall": 1.0}}], "edge_aliasing", 1.0)
    assert best is None and closest is None
