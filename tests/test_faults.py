"""Faults a machine brings: SIGKILL at any moment of a writer, then a rerun; a disk that fills on the way.

Each writer (analyze, sweep, regress, export) is killed at 20 seeded moments
spread over its own run's duration, measured first (:mod:`killing`). After
each kill the result folder holds the previous result or the new one, whole,
never a mix; the rerun that follows exits as a clean run does, its result's
figures and file set are the clean run's, and nothing is stale: no staged,
swapped-out or temporary file, no lock (the killed run's, which no process
holds, the rerun takes and removes), nothing in the temp folder. The killed run writes a result that differs from the
rerun's (another map size, resolution, seed or check), so a half-done swap
would show as a mix.

On a disk that fills on the way (a small tmpfs, filled but for a few
kilobytes) each writer (analyze, compare, export, sweep, regress) ends in
one line and exit 2, its previous result intact and nothing half-written
beside it; with the space back, a rerun writes its result whole.
"""

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from killing import shares

pytestmark = pytest.mark.gl

KILLS = 20
SCENE = ["sphere-over-plane", "--resolution", "32x24"]
ANALYZE = ["analyze", *SCENE, "-t", "shadow_map", "--repeats", "0", "-q"]
SWEEP = ["sweep", *SCENE, "--param", "shadow_map.size=32,64", "--metric", "misclassified", "--repeats", "0", "-q"]
FAILING_CHECK = """[[check]]
scene = "sphere-over-plane"
resolution = [32, 24]
technique = "shadow_map"
options = {{size = {size}}}
[check.metrics]
misclassified = {{max = -1}}
"""  # a bound no run holds: every run writes the check's report
BASELINES = {"check.toml": FAILING_CHECK.format(size=256), "other.toml": FAILING_CHECK.format(size=64)}
STALE = (".new-", ".old-", ".tmp", ".hybrid-probe-")  # staged and swapped-out sets, atomic writes' temp files, write probes


@dataclass(frozen=True)
class Writer:
    """A command that writes: the command line rerun (as a clean run) and a killed one whose result differs, and how to read what they wrote."""

    rerun: list
    killed: list
    whole: Callable  # (work folder): asserts what is there is one run's result
    result: Callable  # (work folder): what a rerun must reproduce
    status: int = 0  # the rerun's exit status
    inputs: dict = field(default_factory=dict)  # files the command lines read: {name: text}


def _place(root):
    """``root`` with the folder the runs work in and the temp folder they get (TMPDIR), which must stay empty."""
    for name in ("work", "tmp"):
        (root / name).mkdir(parents=True)
    return root


def _env(place):
    return {"TMPDIR": str(place / "tmp")}


def _run(hybrid, place, arguments):
    return hybrid.run(arguments, place / "work", env=_env(place))


def _files(folder):
    """Every path under ``folder``, hidden ones (locks) included, relative to it."""
    return sorted(str(path.relative_to(folder)) for path in Path(folder).rglob("*"))


def _assert_nothing_stale(place):
    stale = [name for name in _files(place / "work") if any(mark in name for mark in STALE)]
    assert not stale and not os.listdir(place / "tmp"), (stale, os.listdir(place / "tmp"))


def _untimed(metrics):
    """``metrics`` but those of a run's wall time (rays per second): what a rerun must reproduce."""
    from hybrid.core.metrics import ANALYSIS

    return {name: value for name, value in metrics.items() if name not in {metric.name for metric in ANALYSIS}}


def _figures(folder):
    """Each result's untimed metrics in ``folder``'s metrics.json."""
    return {key: _untimed(result["metrics"]) for key, result in json.loads((folder / "metrics.json").read_text())["results"].items()}


def _assert_whole_set(folder):
    """``folder``, if there, is one run's set: the files its manifest lists and no other."""
    if folder.exists():
        listed = json.loads((folder / "manifest.json").read_text())["files"]
        assert sorted(os.listdir(folder)) == sorted([*listed, "manifest.json"])


def _assert_whole_report(folder):
    """``folder``, if there, is one run's report: a whole set, and metrics.json counts the misclassified pixels report.exr holds."""
    from hybrid.compare.error_classes import MISCLASSIFIED
    from hybrid.report.exr import read_exr

    _assert_whole_set(folder)
    if folder.exists():
        layers, _ = read_exr(folder / "report.exr")
        for key, metrics in _figures(folder).items():
            if "misclassified_pixels" in metrics:
                assert metrics["misclassified_pixels"] == int(np.isin(layers[f"{key}.error_class"], MISCLASSIFIED).sum())


def _assert_whole_export(folder):
    """``folder``, if there, is one export: a whole set whose G-buffer has camera.json's resolution."""
    from hybrid.report.exr import read_exr

    _assert_whole_set(folder)
    if folder.exists():
        width, height = json.loads((folder / "camera.json").read_text())["resolution"]
        assert read_exr(folder / "gbuffer.exr")[0]["depth"].shape == (height, width)


def _export(folder):
    return {name: (folder / name).read_bytes() for name in sorted(os.listdir(folder))}  # an export is exact: byte for byte


def _regress_reports(work):
    return {folder.name: _figures(folder) for folder in sorted((work / "regress").iterdir()) if not folder.name.startswith(".")}


def _assert_whole_sweep(work):
    """Every record and front file of the sweep in ``work`` is whole JSON (each is written atomically)."""
    for path in [*work.glob("sweep/sweep/*/*.json"), *work.glob("sweep/pareto.json")]:
        json.loads(path.read_text())


def _sweep(work):
    """The sweep's records (result, options, untimed metrics) and the errors of its fronts."""
    records = [record for path in sorted(work.glob("sweep/sweep/*/*.json")) for record in json.loads(path.read_text())["records"]]
    rows = json.loads((work / "sweep" / "pareto.json").read_text())
    return (sorted((r["result"], json.dumps(r["options"], sort_keys=True), json.dumps(_untimed(r["metrics"]), sort_keys=True)) for r in records),
            sorted((row["result"], row["metric"], row["options"], row["error"]) for row in rows))  # fmt: skip


WRITERS = {
    "analyze": Writer([*ANALYZE, "--out", "report"], [*ANALYZE, "--shadow-map-size", "64", "--out", "report"],
                      lambda work: _assert_whole_report(work / "report"), lambda work: _figures(work / "report")),
    "export": Writer(["export", *SCENE, "--out", "export"], ["export", "sphere-over-plane", "--resolution", "24x16", "--out", "export"],
                     lambda work: _assert_whole_export(work / "export"), lambda work: _export(work / "export")),
    "regress": Writer(["regress", "check.toml", "-q", "--out", "regress"], ["regress", "other.toml", "-q", "--out", "regress"],
                      lambda work: [_assert_whole_report(folder) for folder in work.glob("regress/[!.]*")], _regress_reports,
                      status=1, inputs=BASELINES),
    # Records are stored by configuration, whatever the seed: the killed run's (seed 1) replace the rerun's, so each computes every configuration.
    "sweep": Writer([*SWEEP, "--out", "sweep"], [*SWEEP, "--seed", "1", "--out", "sweep"], _assert_whole_sweep, _sweep),
}  # fmt: skip


@pytest.mark.slow  # 20 kills and reruns a command: 10 to 45 s each on 2 cores
@pytest.mark.parametrize("command", list(WRITERS))
def test_a_writer_killed_at_any_moment_leaves_one_whole_result_and_its_rerun_gives_the_clean_one(hybrid_server, tmp_path, command):
    writer = WRITERS[command]
    clean, place = _place(tmp_path / "clean"), _place(tmp_path / "killed")
    for folder in (clean, place):
        for name, text in writer.inputs.items():
            (folder / "work" / name).write_text(text)
    assert _run(hybrid_server, clean, writer.rerun).status == writer.status
    expected, files = writer.result(clean / "work"), _files(clean / "work")
    first = _run(hybrid_server, place, writer.killed)  # its length, and a previous result for the first kill
    assert not first.killed and first.status == writer.status, first.stderr
    for share in shares(KILLS, seed=sum(map(ord, command))):
        hybrid_server.kill(writer.killed, place / "work", share, first.seconds, env=_env(place))
        writer.whole(place / "work")
        again = _run(hybrid_server, place, writer.rerun)
        assert again.status == writer.status, again.stderr
        assert writer.result(place / "work") == expected
        assert _files(place / "work") == files
        _assert_nothing_stale(place)


ROOM = 64 * 1024  # what the filled disk has left: room for a lock, a probe and some files of a result, not for all
COMPARE = ["compare", *SCENE, "--skip-registration-check", "-q"]
FULL_DISK = {  # (the first run's command line, the second's, whose result differs, and their exit status)
    "analyze": ([*ANALYZE, "--out", "disk/out"], [*ANALYZE, "--shadow-map-size", "64", "--out", "disk/out"], 0),
    "compare": ([*COMPARE, "--visibility", "sun=lit.npy", "--out", "disk/out"], [*COMPARE, "--visibility", "sun=half.npy", "--out", "disk/out"], 0),
    "export": (["export", *SCENE, "--out", "disk/out"], ["export", "sphere-over-plane", "--resolution", "24x16", "--out", "disk/out"], 0),
    "sweep": ([*SWEEP, "--out", "disk/out"], [*SWEEP, "--param", "shadow_map.filter=none,pcf", "--out", "disk/out"], 0),
    "regress": (["regress", "check.toml", "-q", "--out", "disk/out"], ["regress", "other.toml", "-q", "--out", "disk/out"], 1),
}  # fmt: skip


def _contents(folder):
    """{path: bytes} of every file under ``folder`` (its lock's too), the filler left out."""
    return {str(path.relative_to(folder)): path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file() and path.name != ".filler"}


@pytest.mark.parametrize("command", list(FULL_DISK))
def test_a_writer_on_a_disk_that_fills_is_one_line_exit_2_and_keeps_its_previous_result_whole(hybrid_server, tmp_path, small_disk, command):
    first, second, status = FULL_DISK[command]
    place = _place(tmp_path)
    for name, text in BASELINES.items():
        (place / "work" / name).write_text(text)
    np.save(place / "work" / "lit.npy", np.ones((24, 32)))
    np.save(place / "work" / "half.npy", np.full((24, 32), 0.5))
    disk = small_disk(place / "work" / "disk")
    done = _run(hybrid_server, place, first)
    assert done.status == status, done.stderr
    previous = _contents(disk.folder)
    disk.fill(leave=ROOM)
    full = _run(hybrid_server, place, second)
    lines = full.stderr.strip().splitlines()
    assert full.status == 2 and len(lines) == 1 and lines[0].startswith("hybrid: error: --out disk/out") and "No space left on device" in lines[0], full.stderr
    now = _contents(disk.folder)
    assert {name: now.get(name) for name in previous} == previous  # nothing of it replaced
    assert all(name.startswith("out/sweep/") and json.loads(now[name])["records"] for name in now.keys() - previous.keys())  # nothing half-written beside it: only whole sweep records, which a rerun keeps
    _assert_nothing_stale(place)
    disk.empty()
    assert _run(hybrid_server, place, second).status == status  # with the space back, the second run writes its result
    _assert_nothing_stale(place)
