"""metrics.json: the stable, machine-readable summary of a run.

Schema (docs/design.md, "Outputs: metrics.json, EXR, previews", *metrics.json*)::

    {"scene": ..., "resolution": [W, H], "seed": ..., "versions": {...},
     "results": {"<technique>:<light>": {"options": {...},
                                         "metrics": {...},
                                         "time_ms": {"wall": f, "gpu": f or null}}}}

Only the required keys are checked; more may be added. Every metric must be
in the metric catalogue (:mod:`hybrid.core.metrics`, derived keys such as
``mae_interval`` included): one it does not declare is refused with a
ValueError naming its key path, as a bug of whatever wrote it. Values are converted
to plain JSON: numpy scalars to Python numbers, arrays and tuples to lists.
JSON has no infinity, so an infinite float is written as the string
``"inf"`` or ``"-inf"`` (e.g. the AO radius of an unbounded definition, a d
statistic over masked pixels only), never as ``null``, which means "no
value"; ``float(x)`` reads either back. NaN is never written: it signals a bug upstream and is refused with a ValueError
naming its key path, e.g. ``results.shadow_map:sun.metrics.mae``.

Keys are sorted and the file is written atomically, so reruns give
byte-identical files and an interrupted run leaves no partial one.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping

import numpy as np

from hybrid.core.metrics import UndeclaredMetric, lookup
from hybrid.report.atomic import atomic_write_text

DOCUMENT_KEYS = ("scene", "resolution", "seed", "versions", "results")
RESULT_KEYS = ("options", "metrics", "time_ms")


def write_metrics_json(path: str | os.PathLike, document: dict) -> None:
    """Validate ``document``, convert it to plain JSON and write it to ``path``."""
    _check_schema(document)
    _check_declared(document)
    atomic_write_text(path, dumps(document) + "\n")


def dumps(value) -> str:
    """``value`` as the JSON text metrics.json uses: plain types, sorted keys, "inf" for infinity, NaN refused."""
    return json.dumps(_plain(value, ""), sort_keys=True, indent=2, allow_nan=False)


def _check_schema(document: Mapping) -> None:
    """Raise ValueError naming the first missing required key."""
    _require(document, DOCUMENT_KEYS, "")
    if not isinstance(document["results"], Mapping):
        raise ValueError("metrics.json: 'results' must be a mapping of result key to result")
    for name, result in document["results"].items():
        if not isinstance(result, Mapping):
            raise ValueError(f"metrics.json: 'results.{name}' must be a mapping")
        _require(result, RESULT_KEYS, f"results.{name}.")


def _check_declared(document: Mapping) -> None:
    """Raise ValueError naming the first metric the catalogue does not declare."""
    for key, result in document["results"].items():
        for name in result["metrics"]:
            try:
                lookup(name)
            except UndeclaredMetric as err:
                raise ValueError(f"metrics.json: 'results.{key}.metrics.{name}': {err}") from None


def _require(mapping: Mapping, keys: tuple[str, ...], prefix: str) -> None:
    for key in keys:
        if key not in mapping:
            raise ValueError(f"metrics.json: missing key '{prefix}{key}'")


def _plain(value, where: str):
    """``value`` as plain JSON types; ``where`` is its key path, for errors."""
    if isinstance(value, np.ndarray | np.generic):
        value = value.tolist()  # Python scalars or nested lists
    if isinstance(value, Mapping):
        return {_key(key, where): _plain(item, _join(where, str(key))) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item, f"{where}[{index}]") for index, item in enumerate(value)]
    if isinstance(value, float):
        return _finite_or_text(value, where)
    if value is None or isinstance(value, str | int):  # bool is an int
        return value
    raise TypeError(f"metrics.json: '{where}' has type {type(value).__name__}, not a JSON type")


def _key(key, where: str) -> str:
    if isinstance(key, str):  # numpy.str_ included
        return str(key)
    raise TypeError(f"metrics.json: key {key!r} under '{where}' is not a string")


def _finite_or_text(value: float, where: str) -> float | str:
    if math.isnan(value):
        raise ValueError(f"metrics.json: '{where}' is NaN")
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key
