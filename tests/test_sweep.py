"""Sweeps: grids, error against map size, resuming after SIGKILL, a Dask cluster of two workers, and the metrics charted."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hybrid.pipeline.sweep import Configuration, configurations, parse_params

HYBRID = [str(Path(sys.executable).parent / "hybrid")]
TINY = ["--resolution", "64x48", "--repeats", "0", "-q"]


def stored(out):
    return {p.name: p.read_text() for p in sorted((out / "sweep").glob("*/[!.]*.json"))}


def metrics_of(out):
    """{configuration: metrics} of a finished sweep, timings left out."""
    return {json.loads(text)["configuration"]: [r["metrics"] for r in json.loads(text)["records"]] for text in stored(out).values()}


def strip_rates(metrics):
    return {k: [{m: v for m, v in r.items() if m != "rays_per_s"} for r in records] for k, records in metrics.items()}


def test_grid_is_swept_per_technique_over_the_product_of_its_options():
    grid = parse_params(["shadow_map.size=256,512", "shadow_map.filter=none,pcf", "pssm.splits=2,4"])
    found = configurations(grid)
    assert len(found) == 4 + 2
    assert Configuration("shadow_map", (("filter", "pcf"), ("size", 512))) in found


def test_a_grid_past_the_ceiling_is_refused_before_its_configurations_are_made():
    from hybrid.core.errors import HybridError
    from hybrid.pipeline.sweep import MAX_CONFIGURATIONS

    values = list(range(1, 1001))
    with pytest.raises(HybridError, match=r"1000000000 configurations; a sweep runs at most"):
        configurations({"shadow_map": {"size": values, "constant_bias": values, "slope_bias": values}})  # a billion: counted, never listed
    assert len(configurations({"shadow_map": {"size": list(range(1, MAX_CONFIGURATIONS + 1))}})) == MAX_CONFIGURATIONS


def test_parsing_a_sweep_of_ten_thousand_values_scans_the_installed_techniques_at_most_once(monkeypatch):
    """Each value rescanned the entry points once (60 ms a value); the scan is cached per process."""
    import importlib.metadata

    scans = []
    real = importlib.metadata.entry_points
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda *a, **k: scans.append(1) or real(*a, **k))
    grid = parse_params(["shadow_map.size=" + ",".join(str(size) for size in range(1, 10001))])
    assert len(grid["shadow_map"]["size"]) == 10000 and len(scans) <= 1


def test_unknown_option_in_a_grid_is_named():
    with pytest.raises(ValueError, match="no option 'sizes'"):
        parse_params(["shadow_map.sizes=1"])


@pytest.mark.gl
def test_map_size_sweep_error_falls_and_writes_front_csv_and_charts(tmp_path):
    out = tmp_path / "report"
    sizes = "256,512,1024,2048,4096"
    subprocess.run([*HYBRID, "sweep", "pillars", "--resolution", "160x120", "--param", f"shadow_map.size={sizes}", "--repeats", "0", "-q", "--out", str(out)], check=True)
    records = sorted((r for rs in metrics_of(out).values() for r in rs), key=lambda m: m["receivers"])
    by_size = {}
    for text in stored(out).values():
        record = json.loads(text)["records"][0]
        by_size[record["options"]["size"]] = record["metrics"]["misclassified"]
    errors = [by_size[s] for s in sorted(by_size)]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    for name in ("pareto.csv", "pareto.json", "pareto_misclassified.png", "pareto_misclassified.svg"):
        assert (out / name).stat().st_size > 0
    assert records


@pytest.mark.gl
def test_sweep_killed_midway_resumes_without_recomputing_and_matches_a_full_run(tmp_path):
    grid = ["--param", "shadow_map.size=64,128,256,512,1024,2048"]
    full, killed = tmp_path / "full", tmp_path / "killed"
    subprocess.run([*HYBRID, "sweep", "sphere-over-plane", *grid, *TINY, "--out", str(full)], check=True)

    process = subprocess.Popen([*HYBRID, "sweep", "sphere-over-plane", *grid, *TINY, "--out", str(killed)])
    deadline = time.monotonic() + 120
    while len(stored(killed)) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    before = stored(killed)
    assert 0 < len(before) < 6, f"kill landed after {len(before)} of 6 configurations"
    mtimes = {p.name: p.stat().st_mtime_ns for p in (killed / "sweep").glob("*/[!.]*.json")}

    subprocess.run([*HYBRID, "sweep", "sphere-over-plane", *grid, *TINY, "--out", str(killed)], check=True)
    after = {p.name: p.stat().st_mtime_ns for p in (killed / "sweep").glob("*/[!.]*.json")}
    assert all(after[name] == mtime for name, mtime in mtimes.items()), "a finished configuration was recomputed"
    assert not list((killed / "sweep").glob("*/.*.tmp.json")), "the killed run's temp file was not cleaned"
    assert strip_rates(metrics_of(killed)) == strip_rates(metrics_of(full))


@pytest.mark.gl
@pytest.mark.slow
def test_dask_cluster_of_two_workers_gives_the_same_results(tmp_path):
    grid = ["--param", "shadow_map.size=64,128,256", "--param", "pssm.splits=1,2"]
    local, cluster = tmp_path / "local", tmp_path / "cluster"
    subprocess.run([*HYBRID, "sweep", "sphere-over-plane", *grid, *TINY, "--out", str(local)], check=True)
    subprocess.run([*HYBRID, "sweep", "sphere-over-plane", *grid, *TINY, "--workers", "2", "--out", str(cluster)], check=True, timeout=300)
    assert strip_rates(metrics_of(cluster)) == strip_rates(metrics_of(local))


def test_a_second_sweep_into_a_store_a_live_sweep_holds_is_refused(tmp_path):
    from hybrid.core.errors import HybridError
    from hybrid.pipeline.sweep import SweepStore

    store = SweepStore(tmp_path, {"scene": "x"})
    with store.hold():
        with pytest.raises(HybridError, match="another hybrid sweep is writing here"):
            with SweepStore(tmp_path, {"scene": "x"}).hold():
                pass
    with SweepStore(tmp_path, {"scene": "x"}).hold():  # released when the first ended
        pass


def test_holding_a_store_removes_what_writes_killed_mid_way_left_in_it_and_in_its_folder(tmp_path):
    """A record, the fronts, a chart and index.html each leave a temp file where a kill lands mid-write; the next sweep removes them all."""
    from hybrid.pipeline.sweep import SweepStore
    from hybrid.report.atomic import atomic_path

    store = SweepStore(tmp_path, {"scene": "x"})
    left = []
    for target in (store.root / "shadow_map" / "0123456789abcdef.json", tmp_path / "pareto.csv", tmp_path / "pareto_mae.png", tmp_path / "index.html"):
        with pytest.raises(KeyboardInterrupt), atomic_path(target) as temp:
            left.append(temp)
            os.link(temp, temp.with_name(temp.name + ".kept"))  # atomic_path removes its temp on a Ctrl-C; a SIGKILL would not
            raise KeyboardInterrupt
    for temp in left:
        os.rename(temp.with_name(temp.name + ".kept"), temp)
    (tmp_path / ".notes.tmp.txt").write_text("the user's")
    with store.hold():
        assert not [temp for temp in left if temp.exists()]
    assert (tmp_path / ".notes.tmp.txt").exists()


@pytest.mark.parametrize("content", [b"[1, 2]", b'{"identity": 3}', b"\xff\xfe", b'{"identity": {"scene": "x"}', b'{"identity": {"scene": "x"}, "records": 5}'])
def test_a_foreign_or_damaged_file_in_a_store_is_no_record_and_its_configuration_is_computed_again(tmp_path, content):
    from hybrid.pipeline.sweep import SweepStore

    store = SweepStore(tmp_path, {"scene": "x"})
    made = Configuration("shadow_map", (("size", 64),))
    store.save(made, [{"result": "shadow_map:sun"}])
    damaged = Configuration("shadow_map", (("size", 128),))
    store.path(damaged).write_bytes(content)
    (store.root / "shadow_map" / "notes.json").write_bytes(content)  # a file no configuration names
    assert store.done(made) and not store.done(damaged)
    assert store.records() == [{"result": "shadow_map:sun"}]


@pytest.mark.gl
@pytest.mark.parametrize("full", ["hybrid.pipeline.sweep.atomic_write_text", "hybrid.report.pareto.atomic_write_text"])  # a record, the fronts
def test_a_disk_that_fills_during_a_sweep_is_one_line_naming_the_folder(tmp_path, monkeypatch, full):
    from hybrid import api
    from hybrid.core.errors import HybridError

    def no_space(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(full, no_space)
    with pytest.raises(HybridError, match=r"^out .*: cannot write the sweep's .*: No space left on device$"):
        api.sweep("sphere-over-plane", ["shadow_map.size=64"], out=tmp_path / "s", resolution=(32, 24), repeats=0)


def test_scene_parameters_multiply_the_grid_and_a_plain_configuration_keeps_its_key():
    found = configurations(parse_params(["pcss.size=512,1024", "light.disk.radius=0.5,1"]))
    assert len(found) == 4 and {c.scene for c in found} == {(("light.disk.radius", 0.5),), (("light.disk.radius", 1.0),)}
    plain = Configuration("pcss", (("size", 512),))
    expected = __import__("hashlib").sha256(json.dumps(["pcss", [["size", 512]]], sort_keys=True).encode()).hexdigest()[:16]
    assert plain.key == expected  # records stored before scene variants existed are still found
    assert Configuration("pcss", (("size", 512),), (("light.disk.radius", 0.5),)).key != plain.key


@pytest.mark.parametrize(
    "param, message",
    [
        ("light.disk.size=1", "unknown light key 'size'"),
        ("light.disk.radius=big", "'big' is not a number"),
        ("light.disk.radius=-1", "positive finite"),
        ("light.disk=1", "light.NAME.KEY=VALUE"),
    ],
)
def test_a_bad_scene_parameter_is_one_line(param, message):
    from hybrid.core.errors import HybridError

    with pytest.raises(HybridError, match=message):
        parse_params([param])


def test_scene_parameters_alone_sweep_the_scenes_default_techniques_at_their_own_options():
    from hybrid.pipeline.sweep import with_default_techniques
    from hybrid.scene.builtin import builtin_scene

    grid = with_default_techniques(parse_params(["light.disk.radius=0.5,1"]), builtin_scene("spheres-under-area-light"))
    found = configurations(grid)
    assert {c.technique for c in found} == {"pcf_soft", "pcss", "rt_soft"} and {c.options for c in found} == {()}
    assert len(found) == 6  # three techniques in two variants
    technique_grid = parse_params(["pcss.size=512", "light.disk.radius=0.5,1"])
    assert with_default_techniques(technique_grid, builtin_scene("spheres-under-area-light")) == technique_grid  # a technique named: only it


@pytest.mark.parametrize(
    "setting, message",
    [(("light.lamp.radius", 1.0), "no light 'lamp'"), (("light.disk.width", 1.0), "a disk light, which has no width")],
)
def test_a_scene_parameter_the_scene_cannot_take_is_named(setting, message):
    from hybrid.core.errors import HybridError
    from hybrid.scene.builtin import builtin_scene
    from hybrid.scene.variants import apply_scene_settings

    with pytest.raises(HybridError, match=message):
        apply_scene_settings(builtin_scene("spheres-under-area-light"), [setting])


@pytest.mark.gl
def test_a_light_size_sweep_gives_a_fixed_pcf_kernel_more_error_under_a_larger_light_and_recommends_per_size(tmp_path):
    out = tmp_path / "report"
    base = [*HYBRID, "sweep", "spheres-under-area-light", "--resolution", "96x72", "--repeats", "0", "-q", "--out", str(out), "--truth", "max_samples=256"]
    subprocess.run([*base, "--param", "pcf_soft.size=512", "--param", "light.disk.radius=0.25,1.5", "--metric", "rmse"], check=True)
    records = [r for text in stored(out).values() for r in json.loads(text)["records"]]
    by_radius = {r["scene"]["light.disk.radius"]: r["metrics"]["rmse"] for r in records}
    assert by_radius[0.25] < by_radius[1.5], by_radius
    assert "pcf_soft:disk [light.disk.radius=0.25]" in (out / "pareto.csv").read_text()
    done = subprocess.run([*HYBRID, "recommend", "spheres-under-area-light", "--resolution", "96x72", "--out", str(out), "--truth", "max_samples=256",
                           "--metric", "rmse", "--max-error", "1"], capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "in light.disk.radius=0.25" in done.stdout and "in light.disk.radius=1.5" in done.stdout


def _soft_record(**metrics):
    return {"result": "pcss:disk", "technique": "pcss", "options": {}, "metrics": metrics, "time_ms": {"wall": 1.0}}


def test_an_asked_for_metric_no_configuration_measured_is_one_error_naming_the_measured_ones():
    from hybrid.api import charted_metrics
    from hybrid.core.errors import HybridError

    records = [_soft_record(rmse_penumbra=0.1, mae="unresolved")]
    with pytest.raises(HybridError, match=r"metrics misclassified: no configuration measured it; measured: rmse_penumbra \(the records are kept\)"):
        charted_metrics(records, ["rmse_penumbra", "misclassified"], print)
    with pytest.raises(HybridError, match="1 of 1 results have it unresolved"):
        charted_metrics(records, ["mae"], print)


def test_a_default_metric_no_configuration_measured_is_left_out_in_one_note():
    from hybrid.api import charted_metrics

    notes = []
    assert charted_metrics([_soft_record(rmse_penumbra=0.1, mae="unresolved")], None, notes.append) == ["rmse_penumbra"]
    assert notes == ["no chart of mae: no configuration measured it (1 of 1 results have it unresolved: a finer truth resolves it)"]


@pytest.mark.gl
def test_a_soft_shadow_sweep_charts_its_own_metrics_by_default_and_never_an_empty_chart(tmp_path):
    out = tmp_path / "report"
    base = [*HYBRID, "sweep", "spheres-under-area-light", "--param", "pcss.size=256", "--param", "light.disk.radius=0.5,2", *TINY, "--out", str(out), "--truth", "max_samples=64"]
    subprocess.run(base, check=True)
    assert (out / "pareto_rmse_penumbra.png").stat().st_size > 0
    assert not list(out.glob("pareto_misclassified.*")) and not list(out.glob("pareto_edge_aliasing.*"))
    charted = {path.stem.removeprefix("pareto_") for path in out.glob("pareto_*.png")}
    rows = list(csv.DictReader((out / "pareto.csv").open()))
    assert {row["metric"] for row in rows} == charted and sum(row["metric"] == "rmse_penumbra" for row in rows) == 2  # both variants

    done = subprocess.run([*base, "--metric", "misclassified"], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "--metric misclassified: no configuration measured it; measured:" in done.stderr and "rmse_penumbra" in done.stderr
    assert not list(out.glob("pareto_misclassified.*"))


@pytest.mark.gl
def test_a_sweep_into_an_analysed_report_keeps_its_page_whole_with_its_previews_and_the_charts(tmp_path, gl_ctx):
    """As make demo does: analyze, then sweep into the same folder; the page is written again with the report's previews and the new charts."""
    from hybrid import api

    out = tmp_path / "demo"
    api.analyze("sphere-over-plane", ["shadow_map"], resolution=(64, 48), repeats=0).write(out)
    previews = sorted(path.name for path in out.glob("*.png"))
    api.sweep("sphere-over-plane", ["shadow_map.size=64,128"], out=out, resolution=(64, 48), repeats=0)
    page = (out / "index.html").read_text(encoding="utf-8")
    charts = sorted(path.name for path in out.glob("pareto_*.png"))
    assert previews and charts
    assert all(f'src="{name}"' in page for name in previews + charts)
    assert "metrics.json" in page  # the report's files are linked, not only what the sweep staged
