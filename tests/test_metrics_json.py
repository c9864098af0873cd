"""metrics.json: required keys, declared metrics, plain JSON values, NaN refused, inf as the string "inf"."""

import json

import numpy as np
import pytest

from hybrid.report.metrics_json import write_metrics_json


def _document():
    return {
        "scene": "scenes/box.json",
        "resolution": (np.int64(64), np.int64(48)),
        "seed": np.int32(0),
        "versions": {"hybrid": "0.1.0"},
        "results": {
            "shadow_map:sun": {
                "options": {"resolution": 1024, "bias": np.float32(0.5), "pcf": np.bool_(True)},
                "metrics": {"mae": np.float64(0.125), "penumbra_width": np.array([1, 2, 3])},
                "time_ms": {"wall": 1.5, "gpu": None},
            }
        },
    }


def test_numpy_types_are_converted(tmp_path):
    path = tmp_path / "metrics.json"
    write_metrics_json(path, _document())
    document = json.loads(path.read_text())
    assert document["resolution"] == [64, 48]
    assert document["seed"] == 0
    result = document["results"]["shadow_map:sun"]
    assert result["options"] == {"resolution": 1024, "bias": 0.5, "pcf": True}
    assert result["metrics"] == {"mae": 0.125, "penumbra_width": [1, 2, 3]}
    assert result["time_ms"] == {"wall": 1.5, "gpu": None}


def test_output_is_sorted_indented_and_reproducible(tmp_path):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    write_metrics_json(first, _document())
    write_metrics_json(second, _document())
    text = first.read_text()
    assert text == second.read_text()
    assert text.startswith('{\n  "resolution"')
    assert text.endswith("}\n")


@pytest.mark.parametrize("key", ["scene", "resolution", "seed", "versions", "results"])
def test_document_keys_are_required(tmp_path, key):
    document = _document()
    del document[key]
    with pytest.raises(ValueError, match=key):
        write_metrics_json(tmp_path / "m.json", document)


@pytest.mark.parametrize("key", ["options", "metrics", "time_ms"])
def test_result_keys_are_required(tmp_path, key):
    document = _document()
    del document["results"]["shadow_map:sun"][key]
    with pytest.raises(ValueError, match=f"results.shadow_map:sun.{key}"):
        write_metrics_json(tmp_path / "m.json", document)


def test_nan_is_refused_with_its_key_path(tmp_path):
    path = tmp_path / "m.json"
    document = _document()
    document["results"]["shadow_map:sun"]["metrics"]["mae"] = np.float32("nan")
    with pytest.raises(ValueError, match=r"results\.shadow_map:sun\.metrics\.mae"):
        write_metrics_json(path, document)
    assert not path.exists()


def test_nan_in_an_array_names_its_index(tmp_path):
    document = _document()
    document["results"]["shadow_map:sun"]["metrics"]["penumbra_width"] = np.array([1.0, np.nan])
    with pytest.raises(ValueError, match=r"metrics\.penumbra_width\[1\]"):
        write_metrics_json(tmp_path / "m.json", document)


def test_infinity_is_written_as_a_string_that_float_reads_back_never_as_null(tmp_path):
    path = tmp_path / "m.json"
    document = _document()
    document["results"]["shadow_map:sun"]["metrics"]["d_p95"] = np.inf
    document["results"]["shadow_map:sun"]["metrics"]["d_median"] = float("-inf")
    write_metrics_json(path, document)
    metrics = json.loads(path.read_text())["results"]["shadow_map:sun"]["metrics"]
    assert metrics["d_p95"] == "inf" and float(metrics["d_p95"]) == np.inf
    assert metrics["d_median"] == "-inf" and float(metrics["d_median"]) == -np.inf


def test_non_json_values_are_refused(tmp_path):
    document = _document()
    document["versions"]["gl_renderer"] = object()
    with pytest.raises(TypeError, match="versions.gl_renderer"):
        write_metrics_json(tmp_path / "m.json", document)


def test_a_metric_the_catalogue_does_not_declare_is_refused_with_its_key_path(tmp_path):
    path = tmp_path / "m.json"
    document = _document()
    document["results"]["shadow_map:sun"]["metrics"]["mae_of_the_moon"] = 0.5
    with pytest.raises(ValueError, match=r"results\.shadow_map:sun\.metrics\.mae_of_the_moon.*metric catalogue"):
        write_metrics_json(path, document)
    assert not path.exists()
