"""The timing protocol: warm-up plus median of repeats, and GPU times only where credible."""

import pytest

from hybrid.core.timing import gpu_time_is_credible, measure


def test_measure_runs_a_warm_up_and_the_repeats():
    calls = []
    result, timing = measure(lambda: calls.append(1) or len(calls), repeats=4)
    assert len(calls) == 5 and result == 5 and timing.repeats == 4


def test_the_spread_is_the_fastest_and_slowest_timed_repeat_around_the_median():
    import time

    pauses = iter([0.05, 0.001, 0.004, 0.012])  # the first is the untimed warm-up
    _, timing = measure(lambda: time.sleep(next(pauses)), repeats=3)
    assert 1.0 <= timing.wall_min <= timing.wall <= timing.wall_max
    assert timing.wall_min < 4.0 <= timing.wall and 12.0 <= timing.wall_max < 50.0  # the warm-up is not a repeat


def test_zero_repeats_runs_once():
    calls = []
    _, timing = measure(lambda: calls.append(1), repeats=0)
    assert len(calls) == 1 and timing.repeats == 1 and timing.gpu is None


def test_software_renderer_timer_queries_are_never_trusted():
    assert not gpu_time_is_credible("llvmpipe (LLVM 15.0.6, 256 bits)", wall_ms=136.0, gpu_ms=130.0)


def test_hardware_timer_query_is_trusted_only_when_it_agrees_with_wall_time():
    assert gpu_time_is_credible("NVIDIA H100 PCIe/PCIe/SSE2", wall_ms=10.0, gpu_ms=8.0)
    assert not gpu_time_is_credible("NVIDIA H100 PCIe/PCIe/SSE2", wall_ms=136.0, gpu_ms=1.3)  # submission only
    assert not gpu_time_is_credible("NVIDIA H100 PCIe/PCIe/SSE2", wall_ms=2.0, gpu_ms=4295.0)  # first query
    assert not gpu_time_is_credible("NVIDIA H100 PCIe/PCIe/SSE2", wall_ms=2.0, gpu_ms=None)


def test_gl_pass_timing_on_a_software_renderer_reports_wall_time_and_says_why(gl_ctx):
    renderer = gl_ctx.info["GL_RENDERER"]
    if "llvmpipe" not in renderer:
        pytest.skip(f"checks the software-renderer path; this context is {renderer}")
    _, timing = measure(lambda: gl_ctx.clear(), repeats=2, ctx=gl_ctx)
    assert timing.gpu is None and "not meaningful on llvmpipe" in timing.source and timing.wall > 0


def test_a_pass_that_opens_the_context_itself_is_finished_and_labelled_with_the_renderer(gl_ctx):
    opened = []

    def first_gl_pass():  # like the G-buffer: the frame's context is opened inside the timed run
        opened.append(gl_ctx)
        gl_ctx.clear()

    _, timing = measure(first_gl_pass, repeats=0, ctx=lambda: opened[0] if opened else None)
    assert timing.source != "wall (CPU pass)"
    assert gl_ctx.info["GL_RENDERER"] in timing.source
