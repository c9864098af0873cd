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
from pathlib import Path

from .core import names


def assert_close_to_truth(scene, technique, *, metric, max_error, options=None, resolution=None, result=None, out=None, seed=0, truth=None):
    """Analyse ``technique`` (with ``options``) on ``scene`` and assert ``metric`` <= ``max_error``; the :class:`~hybrid.api.Report`.

    ``scene`` is anything :func:`hybrid.load_scene` takes (a built-in
    scene's name, a scene file, a dict, a Scene); its ``[truth]`` table sets
    the AO truth's sampling, ``truth`` ({option: value}) over it. ``result``
    picks the result key where the technique writes several (one per
    light). A metric against a sampled truth fails only where its 95%
    interval lies wholly above the bound (the truth's noise cannot fail it).
    """
    from .api import analyze

    report = analyze(scene, [technique], options={technique: dict(options or {})}, resolution=resolution, truth=truth, seed=seed, repeats=0)
    results = report.results
    keys = [result] if result else [k for k in results if names.parse(k).subject == technique and metric in results[k].metrics]
    assert keys and keys[0] in results, f"{technique} on {report.source} wrote no result with '{metric}' (results: {', '.join(results)})"
    measured = results[keys[0]]
    value, interval = measured.metrics[metric], measured.interval(metric)
    failed = (interval[0] > max_error) if interval else not (isinstance(value, (int, float)) and value <= max_error)
    if failed:
        folder = Path(out) if out else Path(tempfile.mkdtemp(prefix=f"hybrid-{technique}-")) / "report"
        report.write(folder)
        shown = f"{value}" + (f" (95% interval {interval[0]:.4g} .. {interval[1]:.4g})" if interval else "")
        raise AssertionError(f"{keys[0]} on {report.source}: {metric} = {shown} exceeds {max_error}; images, truth and error maps in {folder}")
    return report
