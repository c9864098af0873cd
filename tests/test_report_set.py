"""A report folder holds one run's complete report or the previous one: never a mix, never stale files."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hybrid.report.exr import read_exr
from hybrid.report.report_set import hold

HYBRID = Path(sys.executable).with_name("hybrid")
TINY = ["--resolution", "64x48", "-q"]


def _analyze(out, *args, wait=True):
    command = [str(HYBRID), "analyze", "sphere-over-plane", *TINY, "--out", str(out), *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=300) if wait else subprocess.Popen(command, stderr=subprocess.DEVNULL)


def _consistent(out):
    """The folder's manifest lists files that all exist, and report.exr and metrics.json come from one run."""
    files = json.loads((out / "manifest.json").read_text())["files"]
    assert all((out / name).is_file() for name in files), files
    seed = json.loads((out / "metrics.json").read_text())["seed"]
    _, metadata = read_exr(out / "report.exr")
    assert json.loads(metadata["run"])["seed"] == seed
    return seed


@pytest.mark.gl
def test_a_rerun_with_fewer_techniques_leaves_no_file_of_the_earlier_run(tmp_path):
    out = tmp_path / "r"
    assert _analyze(out, "-t", "shadow_map", "-t", "pssm").returncode == 0
    assert (out / "pssm.png").is_file()
    assert _analyze(out, "-t", "shadow_map").returncode == 0
    assert not (out / "pssm.png").exists() and (out / "shadow_map.png").is_file()


@pytest.mark.gl
@pytest.mark.slow
def test_a_run_killed_at_any_moment_leaves_the_previous_complete_report_or_the_new_one(tmp_path):
    out = tmp_path / "r"
    assert _analyze(out, "-t", "shadow_map", "--seed", "0").returncode == 0
    seen = set()
    for delay in (0.2, 0.5, 0.8, 1.1, 1.4, 1.7, 2.0, 2.5, 3.0):
        process = _analyze(out, "-t", "shadow_map", "--seed", str(int(delay * 10)), wait=False)
        time.sleep(delay)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        if out.exists():
            seen.add(_consistent(out))
        else:  # killed between the two renames: the next run puts the previous report back
            assert list(tmp_path.glob(".r.old-*"))
    assert _analyze(out, "-t", "shadow_map", "--seed", "0").returncode == 0  # repairs, then replaces whole
    _consistent(out)
    assert not list(tmp_path.glob(".r.new-*")) and not list(tmp_path.glob(".r.old-*"))


@pytest.mark.gl
def test_the_same_seed_gives_the_same_metrics_apart_from_timing(tmp_path):
    def metrics(out):
        assert _analyze(out, "-t", "shadow_map", "-t", "ssao", "--truth", "max_samples=64").returncode == 0
        document = json.loads((out / "metrics.json").read_text())
        for result in document["results"].values():
            result.pop("time_ms")
            result["metrics"].pop("rays_per_s", None)
        return document

    assert metrics(tmp_path / "a") == metrics(tmp_path / "b")


def test_a_second_run_into_a_folder_a_live_run_holds_is_refused(tmp_path):
    out = tmp_path / "r"
    with hold(out):
        done = _analyze(out, "-t", "shadow_map")
    assert done.returncode == 2 and "another hybrid run is writing this report" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("fault", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_report_that_fails_half_written_leaves_the_previous_one_and_no_staged_folder(tmp_path, fault):
    from hybrid.report.report_set import publish

    out = tmp_path / "r"
    publish(out, lambda staged: [_touch(staged / "report.exr")])

    def fills_the_disk(staged):
        _touch(staged / "report.exr")
        raise fault

    with pytest.raises(type(fault)):
        publish(out, fills_the_disk)
    assert sorted(os.listdir(tmp_path)) == ["r"] and sorted(os.listdir(out)) == ["manifest.json", "report.exr"]


def _touch(path):
    path.write_bytes(b"")
    return path


def test_a_run_leaves_no_lock_and_one_that_fails_before_its_report_leaves_no_folder_it_made(tmp_path):
    from hybrid.report.report_set import publish

    with hold(tmp_path / "a" / "b" / "r") as out:
        publish(out, lambda staged: [_touch(staged / "report.exr")])
    assert sorted(os.listdir(tmp_path / "a" / "b")) == ["r"]
    with pytest.raises(KeyboardInterrupt), hold(tmp_path / "c" / "d" / "r"):
        raise KeyboardInterrupt  # a shader that does not compile, a Ctrl-C: anything before the report is written
    assert sorted(os.listdir(tmp_path)) == ["a"]


def test_a_lock_file_removed_by_the_run_that_held_it_is_opened_again_not_shared(tmp_path):
    """A run that opened the lock file just before its holder removed it must not hold the removed file while a third holds the new one."""
    import fcntl

    from hybrid.core.errors import HybridError
    from hybrid.report.report_set import exclusive

    path = tmp_path / ".r.lock"
    opened = open(path, "a")  # the second run's handle on the first run's file, opened before it was removed
    path.unlink()
    with exclusive(path, HybridError("busy")):
        fcntl.flock(opened, fcntl.LOCK_EX | fcntl.LOCK_NB)  # the removed file is free: a run that took it ...
        assert not os.path.samestat(os.stat(path), os.fstat(opened.fileno()))  # ... holds another file than the lock, and exclusive tries again
        with pytest.raises(HybridError, match="busy"):
            with exclusive(path, HybridError("busy")):
                pass
    opened.close()
    assert not path.exists()
