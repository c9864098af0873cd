"""The error-budget recommender: the cheapest measured configuration whose error is within a budget."""

from .pareto import group_label, is_number, variant_label


def variants(records):
    """The records by scene variant ("" for a sweep of the scene as it is): {label: records}."""
    out = {}
    for record in records:
        out.setdefault(variant_label(record), []).append(record)
    return out


def recommend(records, metric, max_error):
    """(cheapest record with ``metric`` <= ``max_error``, or None; the record closest to the budget).

    Cheapest is by median wall time. The closest is the one with the smallest
    error (ties: the cheaper), shown when nothing meets the budget.
    """
    measured = [r for r in records if is_number(r["metrics"].get(metric))]  # masked (None) or "unresolved" cannot compete
    if not measured:
        return None, None
    within = [r for r in measured if r["metrics"][metric] <= max_error]
    best = min(within, key=lambda r: (r["time_ms"]["wall"], r["metrics"][metric])) if within else None
    closest = min(measured, key=lambda r: (r["metrics"][metric], r["time_ms"]["wall"]))
    return best, closest


def describe(record, metric):
    options = ", ".join(f"{k}={v}" for k, v in sorted(record["options"].items()))
    time = record["time_ms"]
    return (
        f"{group_label(record)} ({options}): {metric} = {record['metrics'][metric]:.4g}, "
        f"{time['wall']:.1f} ms wall per frame [{record.get('renderer')}]"
    )
