"""three.js's shadow maps measured against hybrid's ray-traced truth, end to end.

    .venv/bin/python examples/threejs/run.py [--scene pillars] [--resolution 320x240] [--out reports/threejs]
                                             [--buffers basic:512,basic:2048,pcf:512,pcf:2048,vsm:512,vsm:2048]

1. ``hybrid export SCENE --resolution WxH --out OUT/export``: the triangles (scene.glb), the camera and
   lights (camera.json), in hybrid's conventions;
2. ``node render.mjs --export OUT/export --out OUT/buffers``: three.js, in headless Chromium on
   SwiftShader, renders the shadow factor of each light (1 lit, 0 shadowed; no shading) with
   BasicShadowMap, PCFShadowMap and VSMShadowMap at each map size, read back with row 0 at the top;
3. ``hybrid compare SCENE --visibility LIGHT=BUFFER --name threejs-TYPE-SIZE`` for each buffer, into
   OUT/compare/threejs-TYPE-SIZE (its report.exr, metrics.json and index.html);

and prints one table: type x size, the misclassified share of receivers and the largest error class.
A buffer hybrid refuses (misregistered: flipped, shifted, inverted, ...) stops the run with hybrid's
one-line reason and exit status 2; a measured share above --max-misclassified (default 2%) exits 1,
so a three.js or Chromium update that breaks the shadows fails CI. Needs node (18+) with
`npm ci` done in examples/threejs, and Chromium (--chromium, default /usr/bin/chromium).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TYPE_NAMES = {"basic": "BasicShadowMap", "pcf": "PCFShadowMap", "vsm": "VSMShadowMap"}


def hybrid_command():
    """The hybrid CLI beside this interpreter (the project's .venv), else the one on PATH."""
    beside = Path(sys.executable).with_name("hybrid")
    return [str(beside)] if beside.exists() else ["hybrid"]


def run(command, **kwargs):
    """Run ``command``; on failure print its output and exit with its status (hybrid's 2 for a refused buffer)."""
    done = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        sys.stderr.write(done.stderr or done.stdout)
        print(f"run.py: {' '.join(map(str, command[:3]))} ... exited {done.returncode}", file=sys.stderr)
        sys.exit(done.returncode)
    return done


def largest_error_class(report, name, light):
    """The error class holding the most receivers among the wrong ones, and its share: from report.exr's error-class layer."""
    from hybrid.compare.error_classes import CLASS_LABELS, LIT, NOT_RECEIVER, SHADOWED
    from hybrid.report.exr import read_exr

    layers, _ = read_exr(report / "report.exr")
    classes = layers[f"{name}:{light}.error_class"].astype(int)
    receivers = int(np.sum(classes != NOT_RECEIVER))
    wrong = {code: int(np.sum(classes == code)) for code in CLASS_LABELS if code not in (NOT_RECEIVER, LIT, SHADOWED)}
    code = max(wrong, key=wrong.get)
    return (CLASS_LABELS[code][0], wrong[code] / receivers) if wrong[code] else ("none", 0.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="pillars")
    parser.add_argument("--resolution", default="320x240")
    parser.add_argument("--out", type=Path, default=Path("reports/threejs"))
    parser.add_argument("--buffers", default="basic:512,basic:2048,pcf:512,pcf:2048,vsm:512,vsm:2048", help="TYPE:SIZE,... with TYPE basic|pcf|vsm")
    parser.add_argument("--chromium", default=os.environ.get("CHROMIUM", "/usr/bin/chromium"))
    parser.add_argument("--node", default=shutil.which("node") or "node")
    parser.add_argument("--max-misclassified", type=float, default=0.02, help="exit 1 where a buffer misclassifies more receivers than this share")
    args = parser.parse_args(argv)
    if not (HERE / "node_modules" / "three").is_dir() or not (HERE / "node_modules" / "puppeteer-core").is_dir():
        sys.exit(f"run.py: run `npm ci` in {HERE} first (three and puppeteer-core are not installed)")

    hybrid = hybrid_command()
    export, buffers, reports = args.out / "export", args.out / "buffers", args.out / "compare"
    times = {}
    start = time.perf_counter()
    run([*hybrid, "export", args.scene, "--resolution", args.resolution, "--out", str(export)])
    times["export"] = time.perf_counter() - start

    start = time.perf_counter()
    shutil.rmtree(buffers, ignore_errors=True)
    run([args.node, str(HERE / "render.mjs"), "--export", str(export), "--out", str(buffers), "--buffers", args.buffers, "--chromium", args.chromium])
    times["render"] = time.perf_counter() - start
    record = json.loads((buffers / "render.json").read_text())

    rows = []
    start = time.perf_counter()
    for buffer in record["buffers"]:
        name = f"threejs-{buffer['type']}-{buffer['size']}"
        report = reports / name
        done = run([*hybrid, "compare", args.scene, "--resolution", args.resolution, "--visibility", f"{buffer['light']}={buffers / buffer['file']}",
                    "--name", name, "--out", str(report), "--json"])  # fmt: skip
        metrics = json.loads(done.stdout)["results"][f"{name}:{buffer['light']}"]["metrics"]
        largest, share = largest_error_class(report, name, buffer["light"])
        rows.append({**{k: buffer[k] for k in ("light", "type", "size", "normal_bias", "bias")}, "misclassified": metrics["misclassified"],
                     "receivers": metrics["receivers"], "largest_error_class": largest, "largest_share": share, "report": str(report)})  # fmt: skip
    times["compare"] = time.perf_counter() - start

    width = max(len(f"{r['largest_error_class']} ({r['largest_share']:.2%})") for r in rows)
    lines = [f"three.js r{record['three']} on {record['glRenderer']}", f"{args.scene} {args.resolution}: {rows[0]['receivers']} receivers", *record["notes"], ""]
    lines.append(f"  {'three.js type':<16} {'size':>5}  {'light':<6} {'misclassified':>13}   largest error class")
    lines.append(" " + "─" * (48 + max(width, 19)))
    for r in rows:
        lines.append(f"  {TYPE_NAMES[r['type']]:<16} {r['size']:>5}  {r['light']:<6} {r['misclassified']:>13.2%}   "
                     f"{r['largest_error_class']} ({r['largest_share']:.2%})")  # fmt: skip
    lines += ["", f"export {times['export']:.1f} s, three.js render {times['render']:.1f} s, {len(rows)} compares {times['compare']:.1f} s; reports in {reports}/"]
    table = "\n".join(lines)
    print(table)
    (args.out / "table.txt").write_text(table + "\n")
    (args.out / "summary.json").write_text(json.dumps({"three": record["three"], "gl_renderer": record["glRenderer"], "rows": rows, "seconds": times}, indent=2) + "\n")
    over = [r for r in rows if r["misclassified"] > args.max_misclassified]
    if over:
        print("run.py: above --max-misclassified " + f"{args.max_misclassified:.2%}: " + ", ".join(f"{r['type']} {r['size']} ({r['misclassified']:.2%})" for r in over), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
