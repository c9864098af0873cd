"""The Python API in a few lines: pillars with two hard-shadow techniques, their misclassified share, an error map, a report.

Run ``python examples/api_example.py REPORT_FOLDER`` (or paste the body into
a notebook). It prints each technique's misclassified share of the sun's
receivers with its 95% interval ("exact" for a truth without noise, as a
hard shadow's is) and the shape of its error-class layer, then writes the
EXR/HTML report to REPORT_FOLDER. ``hybrid analyze pillars --resolution
96x72 -t shadow_map -t pssm --repeats 0`` gives the same numbers
(tests/test_api.py checks it).
"""

import sys

import numpy as np

import hybrid

scene = hybrid.load_scene("pillars", resolution=(96, 72))
report = hybrid.analyze(scene, ["shadow_map", "pssm"], repeats=0)

for key, result in report.results.items():
    interval = result.interval("misclassified")
    shown = "exact" if interval is None else f"[{interval[0]:.6g}, {interval[1]:.6g}]"
    classes = result.layer("error_class")  # per pixel: hybrid.compare.error_classes.CLASS_LABELS
    print(f"{key}: misclassified {result.metrics['misclassified']!r} (95% interval: {shown}); "
          f"error_class {classes.shape} {classes.dtype}, {np.unique(classes).size} classes; {result.time_ms['wall']:.1f} ms")  # fmt: skip

folder = sys.argv[1] if len(sys.argv) > 1 else "reports/api-example"
files = report.write(folder)
print(f"wrote {len(files)} files to {folder}")
