"""A pytest helper for your own suite: assert that a technique stays close to the ray-traced truth.

::

    from hybrid.testing import assert_close_to_truth

    def test_my_shadow_map_settings_stay_accurate():
        assert_close_to_truth("long-field", "pssm", metric="edge_aliasing", max_error=0.02,
                              options={"splits": 4}, resolution=(320, 180))

On failure the message names the metric, its value (and interval, for a
sampled truth), the bound, and the folder where the technique's image, the
truth and the error maps were written.
"""

import tempfile
from dataclasses import replace
from pathlib import Path

from .core import names


def assert_close_to_truth(scene, technique, *, metric, max_error, options=None, resolution=None, result=None, out=None, seed=0):
    """Analyse ``technique`` (with ``options``) on ``scene`` and assert ``metric`` <= ``max_error``.

    ``scene`` is a built-in scene's name or a scene file; ``result`` picks
    the result key where the technique writes several (one per light). A
    metric against a sampled truth fails only where its 95% interval lies
    wholly above the bound (the truth's noise cannot fail it).
    """
    from .pipeline.analysis import Settings, analyze, select_techniques
    from .report.write import write_report
    from .scene.source import load_scene

    loaded = load_scene(scene, "x".join(map(str, resolution)) if resolution else None)
    loaded = replace(loaded, techniques=(technique,))
    analysis = analyze(loaded, select_techniques(loaded, {technique: dict(options or {})}), settings=Settings(seed=seed), repeats=0)
    results = analysis.document["results"]
    keys = [result] if result else [k for k in results if names.parse(k).subject == technique and metric in results[k]["metrics"]]
    assert keys and keys[0] in results, f"{technique} on {scene} wrote no result with '{metric}' (results: {', '.join(results)})"
    metrics = results[keys[0]]["metrics"]
    value, interval = metrics[metric], metrics.get(f"{metric}_interval")
    failed = (interval[0] > max_error) if interval else not (isinstance(value, (int, float)) and value <= max_error)
    if failed:
        folder = Path(out) if out else Path(tempfile.mkdtemp(prefix=f"hybrid-{technique}-"))
        write_report(analysis, folder, source=str(scene), options={technique: dict(options or {})})
        shown = f"{value}" + (f" (95% interval {interval[0]:.4g} .. {interval[1]:.4g})" if interval else "")
        raise AssertionError(f"{keys[0]} on {scene}: {metric} = {shown} exceeds {max_error}; images, truth and error maps in {folder}")
