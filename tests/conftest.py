"""Shared fixtures: the GL context, skipped with the reason where there is none; hybrid's command line run in forked children; a small disk to fill."""

import os
import subprocess

import pytest

from hybrid.raster.gl import GLUnavailableError, create_context


@pytest.fixture(scope="session")
def gl_ctx():
    """The process's headless OpenGL context; skips the test where EGL or GL is missing."""
    try:
        return create_context()
    except GLUnavailableError as exc:
        pytest.skip(str(exc))


@pytest.fixture(scope="session")
def hybrid_server():
    """:class:`killing.Hybrid`: hybrid's command lines, each a child forked from one process that imported hybrid once (no 3 s of imports a run)."""
    from killing import Hybrid

    server = Hybrid()
    yield server
    server.close()


@pytest.fixture
def run_scene(run_techniques):
    """Analyse a built-in scene at a small resolution with the named techniques only: ``run_scene(name, (W, H), shadow_map={...})``."""

    def run(name, resolution, **techniques):
        return run_techniques(name, resolution, techniques)

    return run


@pytest.fixture
def run_techniques(gl_ctx):
    """Analyse a built-in scene with only the named techniques: ``run_techniques(name, (W, H), {technique: options})``."""
    from dataclasses import replace

    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene

    def run(name, resolution, techniques, seed=0):
        scene = replace(builtin_scene(name).with_resolution(*resolution), techniques=tuple(techniques))
        return analyze(scene, select_techniques(scene, techniques), settings=Settings(seed=seed), repeats=0)

    return run


def point_lit_scenes():
    """The built-in scenes whose lights are point-like (directional, spot, point): where hard-shadow techniques run.

    The hard cases (hybrid.scene.hard_cases) are left out: made to break
    things, they hold their own properties (tests/test_hard_cases.py).
    """
    from hybrid.scene.builtin import BUILTIN_SCENES, builtin_scene
    from hybrid.scene.hard_cases import HARD_CASES

    return [name for name in BUILTIN_SCENES if name not in HARD_CASES and all(light.kind != "area" for light in builtin_scene(name).lights)]


def run_with(name, resolution, techniques, tolerance=0.03):
    """The results of built-in scene ``name`` with ``techniques`` (options by name), AO truth at ``tolerance``."""
    from dataclasses import replace

    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene
    from hybrid.truth.ambient_occlusion import TruthSampling

    scene = replace(builtin_scene(name).with_resolution(*resolution), techniques=tuple(techniques))
    settings = Settings(ao_truth=TruthSampling(tolerance=tolerance, max_samples=512))
    return analyze(scene, select_techniques(scene, techniques), settings=settings, repeats=0).document["results"]


def traced_ao_definitions(graph):
    """The AO definitions (their truth subjects) the analysis's one AO truth pass traces."""
    from hybrid.truth.ambient_occlusion import AOTruthPass

    return {d.truth for p in graph.passes.values() if isinstance(p, AOTruthPass) for d in p.definitions}


class SmallDisk:
    """A small tmpfs mounted on ``folder``, filled on demand: where a writer meets a full disk."""

    SIZE = "8m"  # room for one small result of each writer (an export, the largest, takes 2.3 MB), then filled

    def __init__(self, folder):
        self.folder, self.filler = folder, folder / ".filler"

    def fill(self, leave=0):
        """Fill the disk but for ``leave`` bytes."""
        stats = os.statvfs(self.folder)
        with open(self.filler, "ab") as filler:
            filler.write(bytes(max(stats.f_bavail * stats.f_frsize - leave, 0)))

    def empty(self):
        """Give the filled space back."""
        self.filler.unlink(missing_ok=True)


@pytest.fixture
def small_disk():
    """``mount(folder)``: a :class:`SmallDisk` on ``folder`` (made), unmounted after the test; skips where a tmpfs cannot be mounted (not root)."""
    mounted = []

    def mount(folder):
        folder.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={SmallDisk.SIZE}", "tmpfs", str(folder)], capture_output=True, text=True)
        if done.returncode:
            pytest.skip(f"cannot mount a tmpfs for a full disk: {done.stderr.strip() or done.returncode}")
        mounted.append(folder)
        return SmallDisk(folder)

    yield mount
    for folder in mounted:
        subprocess.run(["umount", "--lazy", str(folder)], check=True)
