"""The timing protocol every pass is measured with.

Wall time is taken after ``ctx.finish()`` (GL is asynchronous: without it a
draw is timed by its submission only), as the median of ``repeats`` runs after
one warm-up run (shader compilation, allocation, caches). GPU time comes from
GL timer queries, but only where they are meaningful: on Mesa's software
rasteriser they are not (measured here: a clear whose wall time after
``finish()`` was 17 ms read 8 ms, and the first query of a context read
4295 ms), so a GPU time is reported only when the renderer is a hardware one
*and* its queries agree with the wall time (:func:`gpu_time_is_credible`);
``source`` says which was used and why. CPU time (``time.process_time``, all
threads) is kept too: for the ray-traced truth it is the real cost. The
fastest and slowest timed repeat (``wall_min``, ``wall_max``) say how far
one median may be trusted on a noisy machine.
"""

import statistics
import time
from dataclasses import asdict, dataclass

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")
# A GPU time is credible when it is at most the wall time (plus rounding) and
# not a vanishing fraction of it: the query then brackets the real work.
CREDIBLE_GPU_FRACTION = (0.2, 1.05)


@dataclass(frozen=True)
class Timing:
    """Median times of one pass in milliseconds, the spread of its wall time, and how they were measured."""

    wall: float
    cpu: float
    gpu: float | None
    repeats: int
    source: str
    wall_min: float
    wall_max: float

    def as_dict(self):
        return asdict(self)


def gpu_time_is_credible(renderer, wall_ms, gpu_ms):
    """True only for a hardware renderer whose timer query agrees with the wall time."""
    if gpu_ms is None or any(name in renderer.lower() for name in SOFTWARE_RENDERERS):
        return False
    low, high = CREDIBLE_GPU_FRACTION
    return low * wall_ms <= gpu_ms <= high * wall_ms


def measure(fn, *, repeats=3, ctx=None):
    """Run ``fn()`` once to warm up, then ``repeats`` times; returns (last result, :class:`Timing`).

    ``ctx`` is a moderngl context, or a callable returning one or None (a
    frame's context, which the pass itself may be the first to open): each
    run with a context is bracketed by a timer query where the context was
    open before it, and ends with ``ctx.finish()`` so the wall time includes
    the GPU's work. ``repeats=0`` runs once, untimed warm-up included, for
    passes too costly to repeat (the truth).
    """
    context = ctx if callable(ctx) else (lambda: ctx)
    runs = 1 + repeats if repeats > 0 else 1
    walls, cpus, gpus = [], [], []
    for _ in range(runs):
        before = context()
        query = before.query(time=True) if before is not None else None
        wall0, cpu0 = time.perf_counter(), time.process_time()
        if query is not None:
            with query:
                result = fn()
        else:
            result = fn()
        after = context()
        if after is not None:
            after.finish()
        walls.append((time.perf_counter() - wall0) * 1e3)
        cpus.append((time.process_time() - cpu0) * 1e3)
        gpus.append(query.elapsed / 1e6 if query is not None else None)
    timed = slice(1, None) if runs > 1 else slice(None)
    wall, cpu = statistics.median(walls[timed]), statistics.median(cpus[timed])
    gpu = statistics.median(gpus[timed]) if None not in gpus[timed] else None
    spread = {"wall_min": min(walls[timed]), "wall_max": max(walls[timed])}
    return result, _labelled(context(), wall, cpu, gpu, runs - 1 if runs > 1 else 1, spread)


def _labelled(ctx, wall, cpu, gpu, repeats, spread):
    if ctx is None:
        return Timing(wall, cpu, None, repeats, "wall (CPU pass)", **spread)
    renderer = ctx.info.get("GL_RENDERER", "unknown")
    if gpu_time_is_credible(renderer, wall, gpu):
        return Timing(wall, cpu, gpu, repeats, f"gpu timer query ({renderer})", **spread)
    return Timing(wall, cpu, None, repeats, f"wall after ctx.finish(); timer queries not meaningful on {renderer}", **spread)
