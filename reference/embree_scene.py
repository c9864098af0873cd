"""A triangle scene traced with Embree, batched over threads.

Traces with Intel Embree 4 (I. Wald et al., "Embree: A Kernel Framework
for Efficient CPU Ray Tracing", ACM TOG 33(4), 2014) behind two queries,
each taking float arrays of rays and returning numpy arrays:

- :meth:`TraceScene.occluded`: any hit on ``[0, tfar]`` (shadow rays);
- :meth:`TraceScene.first_hit`: closest hit (primary rays).

Two bindings trace the same scene, robust, from the same indexed mesh:
:mod:`reference.embree_calls` (``binding="embree_calls"``, the default),
Embree 4's own calls in packets from compiled loops on the very library
``embreex`` ships, and ``embreex``'s ``EmbreeScene.run``
(``binding="embreex"``), one ray at a time, which the scene falls back to,
with a warning that says why, where the first cannot be loaded. They give
the same answers bit for bit (``tests/test_embree_calls.py``); the first is
faster (``benchmarks/truth_throughput.py``). :attr:`TraceScene.embreex_scene`
is ``embreex``'s scene of the same mesh, built on first use (the
benchmarks' baseline).

Behaviour of ``embreex`` 4.4 the ``embreex`` binding relies on (measured),
and that :mod:`reference.embree_calls` reproduces:

- ``run(o, d, dists, query='OCCLUDED')`` returns int32, 0 for a hit and -1
  for a miss; a hit exactly at ``tfar`` counts; ``tnear`` is always 0;
- ``run(o, d, dists, output=1)`` returns a dict with ``tfar``, ``primID``,
  ``geomID``, ``u``, ``v`` and the *unnormalised* ``Ng``; a miss has primID
  -1, Ng 0 and keeps its tfar. It writes ``tfar`` back *into* ``dists``, so a
  private copy is passed;
- all arrays must be float32 (float64 raises); ``dists`` may be ``inf``;
- ``dists`` must be writable (a read-only array raises); origins and
  directions may be read-only strided views, such as one direction
  broadcast to every ray with stride 0;
- ``run`` releases the GIL, so chunks traced on a thread pool run in
  parallel. Its first call commits the scene, which is not thread-safe, so
  the constructor commits it with one dummy ray;
- a direction array with a single row is silently broadcast to all origins;
  this module always passes (N, 3) arrays (a shared direction as a
  broadcast view).

Batches are cut into chunks traced on a thread pool that the scene keeps.
:meth:`TraceScene.occluded_chunked` also builds each chunk's rays on the
pool, so that the caller's numpy work (which releases the GIL too) runs on
every core next to Embree: that is how the hard-shadow truth offsets its ray
origins.
"""

from __future__ import annotations

import math
import os
import threading
import warnings
from concurrent.futures import ThreadPoolExecutor
from queue import Empty, SimpleQueue
from typing import Callable

import numpy as np

from . import embree_calls
from .ray_offset import offset_ray_origin, offset_scale

__all__ = ["TraceScene", "embree_rays"]

#: Rays per chunk below which splitting is not worth a thread hand-off.
_MIN_CHUNK = 4096
#: Rays per chunk above which more chunks are made, so that the numpy work
#: on a chunk (offsetting its origins, say) stays close to the caches.
_MAX_CHUNK = 65536
#: Chunks per worker, at least: several, so that uneven chunks still balance.
_CHUNKS_PER_WORKER = 8
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _validate_mesh(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(vertices)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {v.shape}")
    if not np.issubdtype(v.dtype, np.number) or not np.all(np.isfinite(v)):
        raise ValueError("vertices must be finite numbers (found NaN, inf or non-numeric values)")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (F, 3), got {f.shape}")
    if f.size and not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must be integer vertex indices, got dtype {f.dtype}")
    f = f.astype(np.int64)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(
            f"face indices must lie in [0, {len(v) - 1}] for {len(v)} vertices, "
            f"found range [{f.min()}, {f.max()}]"
        )
    if np.abs(v).max(initial=0.0) > _FLOAT32_MAX:
        raise ValueError("vertices overflow float32, which Embree traces")
    return v.astype(np.float64), f


def _as_float32(array) -> np.ndarray:
    """``array`` rounded to C-contiguous float32 (through float64 unless it is float32 already)."""
    a = np.asarray(array)
    if a.dtype != np.float32:
        a = np.asarray(a, dtype=np.float64)
    return np.ascontiguousarray(a, dtype=np.float32)


def embree_rays(origins, directions, *, normalise: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Validate rays and return them as Embree traces them: float32 (N, 3) arrays.

    A (3,) direction is checked once and repeated for every origin, as a
    read-only broadcast view. With ``normalise`` the directions are divided
    by their length in float64 before rounding to float32, so that ``t``
    along them is a distance. Valid float32 rays come back without a copy,
    so validating each chunk of a batch again costs little.
    """
    shape = np.shape(origins)
    if len(shape) != 2 or shape[1] != 3:
        raise ValueError(f"origins must have shape (N, 3), got {shape}")
    if np.shape(directions) not in ((3,), (1, 3), (shape[0], 3)):
        raise ValueError(f"directions must have shape (3,) or ({shape[0]}, 3), got {np.shape(directions)}")
    o32 = _as_float32(origins)
    d32 = _as_float32(directions).reshape(-1, 3)
    if not (np.all(np.isfinite(o32)) and np.all(np.isfinite(d32))):
        raise ValueError("ray origins and directions must be finite in float32")
    if np.any((d32[:, 0] == 0.0) & (d32[:, 1] == 0.0) & (d32[:, 2] == 0.0)):  # (a reduction over axis 1 of width 3 costs ten times as much)
        raise ValueError("ray directions contain zero vectors")
    if normalise:
        d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
        d32 = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
    return o32, (d32 if len(d32) == len(o32) else np.broadcast_to(d32, o32.shape))


def _validate_tfar(tfar, n: int) -> np.ndarray:
    """``tfar`` as a fresh, writable float32 (n,) array (embreex may write to it).

    Rounded toward zero, never past the requested end: a shadow segment must
    not grow onto the light. A scalar is rounded once and repeated.
    """
    t = np.asarray(tfar, dtype=np.float64)
    if t.ndim > 1 or (t.ndim == 1 and t.shape[0] != n):
        raise ValueError(f"tfar must be a scalar or have shape ({n},), got {t.shape}")
    if np.any(np.isnan(t)) or np.any(t < 0.0):
        raise ValueError("tfar must be non-negative (inf allowed)")
    t32 = np.where(t > _FLOAT32_MAX, np.inf, t).astype(np.float32)
    t32 = np.where(t32.astype(np.float64) > t, np.nextafter(t32, np.float32(0)), t32)
    return np.full(n, t32, dtype=np.float32) if t.ndim == 0 else t32


class TraceScene:
    """An immutable triangle mesh ready for Embree ray queries.

    Parameters
    ----------
    vertices : (V, 3) float
        Vertex positions; traced in float32.
    faces : (F, 3) int
        Triangle vertex indices. ``prim_id`` results index this array.
    threads : int, optional
        Worker threads for batched queries; default ``os.cpu_count()``.
    robust : bool
        Build with Embree's robust flag (no watertightness-breaking
        shortcuts). On by default: this is the ground truth.
    binding : {None, "embree_calls", "embreex"}
        What traces: :mod:`reference.embree_calls` (raising
        :class:`reference.embree_calls.Unavailable` if it cannot be loaded),
        ``embreex``, or by default the first, else ``embreex`` with a
        warning naming the reason (:attr:`binding` says which).

    Raises
    ------
    ValueError
        If vertices are not finite or face indices are out of range.
    """

    def __init__(self, vertices, faces, *, threads: int | None = None, robust: bool = True, binding: str | None = None):
        if binding not in (None, "embree_calls", "embreex"):
            raise ValueError(f"binding must be 'embree_calls' or 'embreex', got {binding!r}")
        v, f = _validate_mesh(vertices, faces)
        self.vertices = v
        self.faces = f
        self.threads = _resolve_threads(threads, os.cpu_count() or 1)
        extent = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) if len(v) else 0.0
        #: The ray-origin offset's scale for this scene's size (reference.ray_offset.offset_scale).
        self.offset_scale = offset_scale(extent)
        self._pools: dict[tuple[int, int], ThreadPoolExecutor] = {}
        self._pools_lock = threading.Lock()
        # An indexed mesh (primID == face index) builds 1.6x faster than the triangle soup of the same
        # float32 corners (benchmarks/embree_build.py); the arrays are kept alive beside the scene.
        self._vertices32 = np.ascontiguousarray(v, dtype=np.float32)
        self._indices32 = np.ascontiguousarray(f, dtype=np.int32)
        self._robust, self._embreex, self._embreex_lock = robust, None, threading.Lock()
        #: The binding that traces: "embree_calls" or "embreex".
        self.binding = "embreex"
        self._calls = None  # the reference.embree_calls.Scene, where that binding traces
        if binding != "embreex":
            try:
                self._calls = embree_calls.Scene(self._vertices32, self._indices32, robust=robust)
                self.binding = "embree_calls"
            except embree_calls.Unavailable as error:
                if binding == "embree_calls":
                    raise
                _warn_fallback(error)
        if self._calls is None:
            self.embreex_scene  # built and committed now, single-threaded

    @property
    def embreex_scene(self):
        """``embreex``'s ``EmbreeScene`` of this mesh, robust as this scene is: what traces with ``binding="embreex"``, and otherwise built on first use (the benchmarks' baseline, ``EmbreeScene.run``)."""
        if self._embreex is None:
            with self._embreex_lock:
                if self._embreex is None:
                    from embreex import mesh_construction, rtcore_scene

                    scene = rtcore_scene.EmbreeScene(robust=self._robust)
                    if len(self._indices32):
                        mesh_construction.TriangleMesh(scene, self._vertices32, self._indices32)
                    # Commit now, single-threaded: embreex commits lazily inside run().
                    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), query="OCCLUDED")
                    self._embreex = scene
        return self._embreex

    _scene = embreex_scene  # the name the benchmarks knew it by

    @property
    def n_triangles(self) -> int:
        return len(self.faces)

    # -- queries ---------------------------------------------------------------

    def occluded(self, origins, directions, tfar, *, threads: int | None = None) -> np.ndarray:
        """True where the ray ``o + t d`` hits a triangle for some ``t`` in ``[0, tfar]``.

        ``t`` is in units of ``|d|`` (directions need not be unit length), so
        with ``d = light - o`` a ``tfar`` just below 1 stops at the light.
        ``tfar`` is a scalar or (N,), ``inf`` for an unbounded ray; a hit at
        exactly ``tfar`` counts. Returns a bool (N,) array.
        """
        o, d = embree_rays(origins, directions)
        t = _validate_tfar(tfar, len(o))
        return self._occluded_map(lambda s: (o[s], d[s], t[s]), len(o), threads)

    def occluded_chunked(self, n: int, rays: Callable[[slice], tuple], *, threads: int | None = None) -> np.ndarray:
        """:meth:`occluded` of ``n`` rays that ``rays`` builds chunk by chunk on the worker threads.

        ``rays(s)`` returns ``(origins, directions, tfar)`` of the rays in the
        slice ``s`` of ``range(n)``, in any form :meth:`occluded` accepts (a
        (3,) direction and a scalar ``tfar`` are shared by the chunk); each
        chunk is validated as it is traced. Building the rays inside the pool
        lets the caller's per-ray numpy work, which releases the GIL, run in
        parallel with Embree instead of before it. The result equals
        :meth:`occluded` of all the rays at once, bit for bit. ``rays`` runs
        on the scene's threads, so it must not query the scene itself.
        """

        def valid_rays(s: slice):
            origins, directions, tfar = rays(s)
            o, d = embree_rays(origins, directions)
            if len(o) != s.stop - s.start:
                raise ValueError(f"rays({s}) built {len(o)} rays, expected {s.stop - s.start}")
            return o, d, _validate_tfar(tfar, len(o))

        return self._occluded_map(valid_rays, n, threads)

    def raw_occluded(self, origins, directions, tfar) -> np.ndarray:
        """:meth:`occluded` as a single call of the scene's binding on one thread (benchmark baseline)."""
        o, d = embree_rays(origins, directions)
        t = _validate_tfar(tfar, len(o))
        return self.occluded_prepared(o, d, t)

    def first_hit(self, origins, directions, *, threads: int | None = None):
        """Closest hit along each ray.

        Directions are normalised (in float64, then rounded to float32) so
        that ``t`` is a distance.

        Returns
        -------
        t : (N,) float64
            Hit distance, ``inf`` on a miss.
        prim_id : (N,) int64
            Index of the hit face, -1 on a miss.
        normal : (N, 3) float64
            Unit geometric normal of the hit face, oriented by its winding
            (counter-clockwise front, right-hand rule), not toward the ray;
            zero on a miss.
        """
        o, d = embree_rays(origins, directions, normalise=True)
        parts = self.map_chunks(lambda s: self._first_hit_chunk(o[s], d[s]), len(o), threads)
        if not parts:
            return np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3))
        t, prim, ng = (np.concatenate(x) for x in zip(*parts))
        return t, prim, ng

    def occluded_prepared(self, o, d, t) -> np.ndarray:
        """One Embree occlusion call, on this thread, of rays already in Embree's form.

        For callers that build valid rays themselves on their own threads (the
        AO truth): ``o``, ``d`` float32 (N, 3), ``t`` a writable float32 (N,)
        tfar, as :func:`embree_rays` and :meth:`occluded` would prepare them;
        nothing is checked. Returns True where blocked.
        """
        if len(o) == 0:
            return np.zeros(0, bool)
        if self._calls is not None:
            return self._calls.occluded(o, d, t, np.empty(len(o), bool), embree_calls.BLOCKED)
        return self._scene.run(o, d, dists=t, query="OCCLUDED") == 0

    def occlusion_codes_prepared(self, o, d, t) -> np.ndarray:
        """One Embree occlusion call, on this thread, of prepared rays (as :meth:`occluded_prepared`): Embree's own int32 answers, 0 where blocked and -1 where not, with no bool array made from them (the AO truth reads them in its compiled sums)."""
        if len(o) == 0:
            return np.zeros(0, np.int32)
        if self._calls is not None:
            return self._calls.occluded(o, d, t, np.empty(len(o), np.int32), embree_calls.CODES)
        return self._scene.run(o, d, dists=t, query="OCCLUDED")

    def escaped_prepared(self, o, d, out) -> None:
        """One Embree occlusion call, on this thread, of unbounded rays already in Embree's form: ``out`` (float32 (N,)) gets 1 where a ray escapes, 0 where it is blocked.

        For the directional hard-shadow truth, whose chunks write their
        visibilities straight into its result: one pass from Embree's int32
        answers (0 hit, -1 miss), with no bool array between, and ``tfar``
        from a per-thread array of ``inf`` that an OCCLUDED query only reads.
        """
        if len(o) and self._calls is not None:
            self._calls.occluded(o, d, _INF32, out, embree_calls.ESCAPED)
        elif len(o):
            np.negative(self._scene.run(o, d, dists=_unbounded(len(o)), query="OCCLUDED"), out=out, casting="unsafe")

    def escaped_offset(self, points, normals, direction, out) -> None:
        """:meth:`escaped_prepared` of the rays along the unit float32 ``direction`` (3,) from ``offset_ray_origin(points, normals, direction, scale=self.offset_scale)``, which it raises the errors of: ``out`` (float32 (N,)) gets 1 where a ray escapes, 0 where it is blocked.

        For the directional hard-shadow truth: with :mod:`reference.embree_calls`
        the origins are offset block by block inside the compiled loop that
        traces them (the same origins, bit for bit), not in a pass of their own.
        """
        if self._calls is not None:
            self._calls.escaped_offset(points, normals, direction, self.offset_scale, out)
        else:
            origins = offset_ray_origin(points, normals, direction, scale=self.offset_scale)
            self.escaped_prepared(origins, np.broadcast_to(direction, origins.shape), out)

    def distance_prepared(self, o, d, t) -> np.ndarray:
        """One Embree DISTANCE call, on this thread, of prepared rays: the first hit's distance, or ``t`` on a miss (float32)."""
        if len(o) == 0:
            return np.zeros(0, np.float32)
        if self._calls is not None:
            return self._calls.intersect(o, d, t)
        return self._scene.run(o, d, dists=t, query="DISTANCE")

    # -- internals -------------------------------------------------------------

    def _occluded_map(self, rays: Callable[[slice], tuple], n: int, threads: int | None) -> np.ndarray:
        """Occlusion of valid float32 rays ``rays(s)``, traced chunk by chunk on the thread pool."""
        hit = self.map_chunks(lambda s: self.occluded_prepared(*rays(s)), n, threads)
        return np.concatenate(hit) if hit else np.zeros(0, bool)

    def _first_hit_chunk(self, o, d):
        if len(o) == 0:
            return np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3))
        tfar = np.full(len(o), np.inf, np.float32)
        if self._calls is not None:
            prim32, ng32 = np.empty(len(o), np.int32), np.empty((len(o), 3), np.float32)
            self._calls.intersect(o, d, tfar, prim32, ng32)
        else:
            res = self._scene.run(o, d, dists=tfar, output=1)
            prim32, ng32 = res["primID"], res["Ng"]
        prim = prim32.astype(np.int64)
        miss = prim < 0
        t = np.where(miss, np.inf, tfar.astype(np.float64))
        ng = ng32.astype(np.float64)
        length = np.linalg.norm(ng, axis=1, keepdims=True)
        # Embree does not report degenerate triangles, so length > 0 on hits.
        ng = np.divide(ng, length, out=np.zeros_like(ng), where=length > 0)
        ng[miss] = 0.0
        return t, prim, ng

    def map(self, work: Callable, items: list, *, threads: int | None = None) -> list:
        """``[work(item) for item in items]`` on the scene's kept thread pool (in order).

        For callers that build rays themselves and trace them with
        :meth:`occluded_prepared` (the AO truth): the same warm threads as
        the scene's own queries. ``work`` must not wait on this pool.
        """
        workers = min(_resolve_threads(threads, self.threads), len(items))
        if workers <= 1:
            return [work(item) for item in items]
        return _drained(self._pool(workers), workers, work, items)

    def map_chunks(self, work: Callable[[slice], object], n: int, threads: int | None = None, *, per_worker: int = _CHUNKS_PER_WORKER) -> list:
        """Run ``work`` on consecutive slices of ``range(n)`` on the thread pool, in the chunks the scene's own queries use; results in order.

        Also for callers that trace each chunk themselves with
        :meth:`escaped_prepared` and write its result into their own output
        (the hard-shadow truth), so that nothing is gathered afterwards.
        ``work`` must not query this scene itself: it would wait for a free
        thread of the same pool. ``per_worker`` is the fewest chunks per
        thread: fewer suit work that makes many small numpy calls a chunk
        (each holds the GIL a moment), more balance uneven chunks.
        """
        workers = _resolve_threads(threads, self.threads)
        per_worker = max(per_worker, math.ceil(n / (workers * _MAX_CHUNK)))
        chunk = max(_MIN_CHUNK, math.ceil(n / (workers * per_worker)))
        slices = [slice(i, min(i + chunk, n)) for i in range(0, n, chunk)]
        if workers == 1 or len(slices) <= 1:
            return [work(s) for s in slices]
        return _drained(self._pool(workers), workers, work, slices)

    def _pool(self, workers: int) -> ThreadPoolExecutor:
        """The scene's pool of ``workers`` threads, started on first use and kept.

        Starting threads anew for every query costs milliseconds, a tenth of
        tracing a million shadow rays. Pools are per process: a child made by
        ``fork()`` inherits no threads, so it starts its own.
        """
        key = (os.getpid(), workers)
        with self._pools_lock:
            if key not in self._pools:
                self._pools[key] = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="TraceScene")
            return self._pools[key]


_thread_unbounded = threading.local()
_INF32 = np.float32(np.inf)  # the tfar every unbounded ray of reference.embree_calls reads
_FALLBACK_WARNED: list = []


def _warn_fallback(error: Exception) -> None:
    """Say once a process that the scenes trace through ``embreex`` and why (``reference.embree_calls`` could not be loaded)."""
    if not _FALLBACK_WARNED:
        _FALLBACK_WARNED.append(error)
        warnings.warn(f"reference.TraceScene traces through embreex, one ray at a time: {error}", RuntimeWarning, stacklevel=3)


def _unbounded(n: int) -> np.ndarray:
    """This thread's float32 ``inf`` array, at least ``n`` long, as its first ``n``: the ``tfar`` of unbounded OCCLUDED queries, which embreex reads and never writes."""
    buffer = getattr(_thread_unbounded, "tfar", None)
    if buffer is None or len(buffer) < n:
        buffer = _thread_unbounded.tfar = np.full(max(n, _MAX_CHUNK), np.inf, np.float32)
    return buffer[:n]


def _drained(pool: ThreadPoolExecutor, workers: int, work: Callable, items: list) -> list:
    """``[work(item) for item in items]`` by ``workers`` tasks on ``pool``, each taking the next item from one shared queue until none is left.

    One task a worker, not one an item: handing every item to the pool
    (``pool.map``) woke the waiting caller, and took the GIL, once an item;
    with hundreds of items on two threads that left each about 5% idle.
    Free workers still take the next item, so uneven items balance. The
    first item to raise stops the others from taking more, and its
    exception is raised here.
    """
    queue: SimpleQueue = SimpleQueue()
    for index in range(len(items)):
        queue.put(index)
    results = [None] * len(items)
    failed = threading.Event()

    def drain() -> None:
        while not failed.is_set():
            try:
                index = queue.get_nowait()
            except Empty:
                return
            try:
                results[index] = work(items[index])
            except BaseException:
                failed.set()
                raise

    for task in [pool.submit(drain) for _ in range(workers)]:
        task.result()
    return results


def _resolve_threads(threads: int | None, default: int) -> int:
    if threads is None:
        return default
    if int(threads) != threads or threads < 1:
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    return int(threads)
