"""Embree 4 called directly, from compiled loops, on the very library ``embreex`` ships.

What it binds
-------------
``libembree4`` as the ``embreex`` wheel installs it (``embreex.libs/`` beside
the package on Linux, ``embreex/.dylibs`` on macOS; the copy ``embreex``'s own
extension links, so one Embree and one TBB are loaded whichever binding runs).
Set-up goes through ``ctypes``: ``rtcNewDevice``, ``rtcGetDeviceProperty``
(the version, and whether 8-wide packets are native), ``rtcGetDeviceError``,
``rtcNewScene``, ``rtcSetSceneFlags`` (``RTC_SCENE_FLAG_ROBUST``, as
``embreex`` sets it), ``rtcSetSceneBuildQuality`` (medium, Embree's and
``embreex``'s default), ``rtcNewGeometry(RTC_GEOMETRY_TYPE_TRIANGLE)``,
``rtcSetNewGeometryBuffer`` for the float3 vertices (16-byte stride, the
padding Embree reads past the last vertex) and the uint3 indices,
``rtcCommitGeometry``, ``rtcAttachGeometry``, ``rtcReleaseGeometry``,
``rtcCommitScene`` and, when the scene goes, ``rtcReleaseScene`` and
``rtcReleaseDevice``: the calls and the buffer layout of ``embreex``'s
``TriangleMesh`` from an indexed mesh, so the BVH is built from the same
input with the same settings. The queries ``rtcOccluded8`` and
``rtcIntersect8`` are called by address from numba kernels
(``_call_packet``: an ``inttoptr`` and a call, so the address is an
argument and the kernels stay in numba's cache), which hold no GIL.

Why
---
``embreex``'s ``EmbreeScene.run`` traces one ray at a time (``rtcOccluded1``
in a Cython loop); its Python-level call per chunk also makes the truths
convert Embree's int32 answers in a second pass and offset the ray origins
in a third. Here a chunk is one compiled call: the rays go to Embree in
packets of 8 (:data:`WIDTH`; native with AVX2), the answers are written in
the caller's form, and the directional shadow truth offsets its origins
(:func:`reference.ray_offset.offset_rows`) block by block inside the same
loop (:meth:`Scene.escaped_offset`). Measured on this 2-core AVX2 machine
(under load), one thread, CPU time: ``pillars``' 0.69 M sun rays (1280x960)
take 19.8 ms in packets against 33.0 ms through ``EmbreeScene.run`` (1.67x),
offset and traced in one call 23.9 ms; ``corner-room``'s 10.8 M AO rays
(512x384, 64 a point) 270 ms against 432 ms (1.60x).
``benchmarks/truth_throughput.py`` and ``benchmarks/ao_truth_throughput.py``
time the truths through both bindings side by side.

The answers are those of ``embreex`` bit for bit on every truth of every
built-in scene (``benchmarks/embree_binding_agreement.py``: shadow rays,
first hits and AO, about 150 M rays, none differs): the scene is built
robust, as ``embreex`` builds it. Packet and single-ray code round Embree's
triangle test apart, though, so a ray aimed exactly at a vertex or at a
point on an edge, most of them ending there, may be answered differently:
up to 37 of 120000 rays that graze a scene's mesh (0.03%), all of them of
those two kinds, where exact rational arithmetic sides with the packets in
81 of 87 checked (``tests/test_embree_calls.py``).

Embree 4 API as used
--------------------
``RTCRay`` is 12 four-byte fields (org xyz, tnear, dir xyz, time, tfar,
mask, id, flags), 16-byte aligned; ``RTCHit`` follows it at byte 48 (Ng xyz,
u, v, primID, geomID, instID[1], and instPrimID where the library was built
with instance arrays, so the buffers here leave room for it). A packet
``RTCRayN``/``RTCHitN`` holds each field as N lanes in turn, aligned to N * 4
bytes, and ``valid`` is N int32 lanes, -1 where a ray is traced. Occlusion
sets ``tfar`` to ``-inf`` where a ray is blocked; intersection sets
``tfar``, ``primID``, ``geomID``, ``u``, ``v`` and the unnormalised ``Ng``
of the closest hit and leaves a miss's ``geomID`` at
``RTC_INVALID_GEOMETRY_ID``. Every ray has ``tnear`` 0, ``mask`` all ones,
``time`` 0, ``flags`` 0, as ``embreex`` sets them. The fifth argument is
``RTCOccludedArguments`` / ``RTCIntersectArguments`` (``flags``,
``feature_mask``, ``context``, ``filter``, ``occluded``/``intersect``),
filled as ``rtcInitOccludedArguments`` fills them (incoherent, every
feature, no context, filter or callback), in a zeroed buffer larger than
the struct (a library built with ``RTC_MIN_WIDTH`` reads one float more). The library's version must be 4.x
(``rtcGetDeviceProperty(RTC_DEVICE_PROPERTY_VERSION)``, e.g. 40400).

Thread safety
-------------
A :class:`Scene` is built and committed in its constructor, on the calling
thread, and never changes after: Embree's queries on a committed scene are
thread-safe, and each kernel call keeps its rays in scratch of its own, so
any number of threads may query one scene at once. The scene and its
device are released when the :class:`Scene` is garbage-collected; callers
hold it for as long as a query runs.

If the library, one of its symbols or an Embree 4 device cannot be had,
:func:`library` raises :class:`Unavailable` with the reason, and
:class:`reference.TraceScene` falls back to ``embreex`` itself, saying so.
This module imports neither numba nor ``embreex`` until it is used.
"""

from __future__ import annotations

import ctypes
import importlib.util
import sys
import threading
import weakref
from pathlib import Path

import numpy as np

from ._jit import njit  # numba imported when a kernel first runs
from .ray_offset import offset_arguments, offset_error, offset_rows

__all__ = ["Scene", "Unavailable", "library"]


class Unavailable(RuntimeError):
    """Embree 4 cannot be called directly here (the message says why); ``embreex`` remains."""


# Embree 4's constants (include/embree4/rtcore_*.h, 4.4.0).
_DEVICE_PROPERTY_VERSION = 0
_DEVICE_PROPERTY_NATIVE_RAY8 = 33
_SCENE_FLAG_ROBUST = 1 << 2
_BUILD_QUALITY_MEDIUM = 1
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX, _BUFFER_TYPE_VERTEX = 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_QUERY_FLAG_COHERENT = 1 << 16  # RTC_RAY_QUERY_FLAG_INCOHERENT is 0
_FEATURE_FLAG_ALL = 0xFFFFFFFF

#: How a kernel writes each ray's answer: Embree's int32 code as ``embreex`` returns it (0 blocked, -1 not),
#: float32 1 where the ray escapes and 0 where blocked, or bool True where blocked.
CODES, ESCAPED, BLOCKED = 0, 1, 2
#: What an intersection kernel writes: the hit's tfar alone (a miss keeps its own), or tfar, primID and Ng.
DISTANCE, HITS = 0, 1
#: Whether packets are traced with ``RTC_RAY_QUERY_FLAG_COHERENT``: no. Embree's coherent traversal
#: traces pillars' sun rays (one shared direction) in 0.75 of the incoherent time (14.9 against 19.8 ms),
#: but on rays that graze the meshes (along their edges, in their faces' planes) it answers differently
#: from the single-ray traversal embreex makes for up to 0.5% of them (and for 0.006% of rays sharing
#: an axis-aligned direction), where incoherent packets differ for at most 0.03%, all aimed exactly at
#: a vertex or a point on an edge. Incoherent packets are fast enough: the truths pass embreex anyway.
COHERENT_PACKETS = False
#: Rays per packet: ``rtcOccluded8``/``rtcIntersect8``, native with AVX2 and AVX-512 (Embree traces a packet
#: of 8 one ray at a time where its ISA has no 8-wide kernels). A constant, so that the kernels' loops over
#: the lanes unroll: with the width a runtime argument the same calls took 1.2x the time.
WIDTH = 8
#: Rays offset at a time by :meth:`Scene.escaped_offset`'s kernel before their packets are traced (in L1/L2).
_OFFSET_BLOCK = 1024

_VOID_P = ctypes.c_void_p
_PROTOTYPES = {  # name: (restype, argtypes)
    "rtcNewDevice": (_VOID_P, [ctypes.c_char_p]),
    "rtcReleaseDevice": (None, [_VOID_P]),
    "rtcGetDeviceProperty": (ctypes.c_ssize_t, [_VOID_P, ctypes.c_int]),
    "rtcGetDeviceError": (ctypes.c_int, [_VOID_P]),
    "rtcNewScene": (_VOID_P, [_VOID_P]),
    "rtcReleaseScene": (None, [_VOID_P]),
    "rtcSetSceneFlags": (None, [_VOID_P, ctypes.c_int]),
    "rtcSetSceneBuildQuality": (None, [_VOID_P, ctypes.c_int]),
    "rtcNewGeometry": (_VOID_P, [_VOID_P, ctypes.c_int]),
    "rtcSetNewGeometryBuffer": (_VOID_P, [_VOID_P, ctypes.c_int, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t, ctypes.c_size_t]),
    "rtcCommitGeometry": (None, [_VOID_P]),
    "rtcAttachGeometry": (ctypes.c_uint, [_VOID_P, _VOID_P]),
    "rtcReleaseGeometry": (None, [_VOID_P]),
    "rtcCommitScene": (None, [_VOID_P]),
}
#: Called from the kernels by address, never through ctypes.
_QUERIES = ("rtcOccluded8", "rtcIntersect8")


def _library_candidates() -> list[Path]:
    """The libembree4 files the installed ``embreex`` wheel ships, found without importing it."""
    spec = importlib.util.find_spec("embreex")
    if spec is None or not spec.submodule_search_locations:
        raise Unavailable("embreex is not installed, and with it the libembree4 this module calls")
    package = Path(next(iter(spec.submodule_search_locations)))
    places = [package.parent / "embreex.libs", package / ".dylibs", package]
    patterns = ("libembree4*.so*", "libembree4*.dylib", "embree4*.dll")
    found = sorted({path for place in places for pattern in patterns for path in place.glob(pattern)})
    if not found:
        raise Unavailable(f"no libembree4 beside the embreex package in {package} (looked in {', '.join(str(p) for p in places)})")
    return found


class _Library:
    """libembree4 loaded through ctypes: its set-up functions with their prototypes, its queries by address, its version."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.dll = ctypes.CDLL(str(path))
        except OSError as error:
            raise Unavailable(f"cannot load {path}: {error}") from None
        for name, (restype, argtypes) in _PROTOTYPES.items():
            function = self._symbol(name)
            function.restype, function.argtypes = restype, argtypes
        self.address = {name: ctypes.cast(self._symbol(name), _VOID_P).value for name in _QUERIES}
        device = self.dll.rtcNewDevice(None)
        if not device:
            raise Unavailable(f"{path}: rtcNewDevice failed (error {self.dll.rtcGetDeviceError(None)})")
        try:
            self.version = int(self.dll.rtcGetDeviceProperty(device, _DEVICE_PROPERTY_VERSION))
            #: Whether this CPU runs Embree's 8-wide packet kernels (else Embree traces a packet ray by ray).
            self.native_packets = bool(self.dll.rtcGetDeviceProperty(device, _DEVICE_PROPERTY_NATIVE_RAY8))
        finally:
            self.dll.rtcReleaseDevice(device)
        if not 40000 <= self.version < 50000:
            raise Unavailable(f"{path} is Embree {self.version_text}, not Embree 4, whose ray layout this module writes")

    def _symbol(self, name: str):
        try:
            return getattr(self.dll, name)
        except AttributeError:
            raise Unavailable(f"{self.path} has no symbol {name}") from None

    @property
    def version_text(self) -> str:
        return f"{self.version // 10000}.{self.version // 100 % 100}.{self.version % 100}"



_LOADED: list = []  # the _Library, or the Unavailable it raised, once tried
_LOAD_LOCK = threading.Lock()


def library() -> _Library:
    """libembree4 as this module calls it, loaded once a process; raises :class:`Unavailable` (the same each time) where it cannot be."""
    with _LOAD_LOCK:
        if not _LOADED:
            try:
                found = _library_candidates()
                _LOADED.append(_Library(found[-1]))
                _install_intrinsics()
            except Unavailable as error:
                _LOADED.append(error)
            except ImportError as error:  # numba or llvmlite missing
                _LOADED.append(Unavailable(f"the compiled calls need numba: {error}"))
    if isinstance(_LOADED[0], Unavailable):
        raise _LOADED[0]
    return _LOADED[0]


def _check(lib: _Library, device, what: str) -> None:
    code = lib.dll.rtcGetDeviceError(device)
    if code:
        raise RuntimeError(f"Embree failed in {what} (RTCError {code})")


def _release(dll, scene, device) -> None:
    dll.rtcReleaseScene(scene)
    dll.rtcReleaseDevice(device)


def _arguments(coherent: bool) -> np.ndarray:
    """An ``RTCOccludedArguments``/``RTCIntersectArguments`` as ``rtcInit*Arguments`` fills it, but for the coherence flag: flags, feature_mask, then null pointers (zeroed room past the struct)."""
    buffer = np.zeros(16, np.uint32)
    buffer[0] = _QUERY_FLAG_COHERENT if coherent else 0
    buffer[1] = _FEATURE_FLAG_ALL
    return buffer


class Scene:
    """One triangle mesh on a device of its own, built robust and committed: Embree 4's queries on it, a chunk a compiled call.

    Parameters
    ----------
    vertices : (V, 3) float32
    indices : (F, 3) integer, each in ``[0, V)`` (checked by the caller); ``primID`` indexes them.
    robust : bool
        ``RTC_SCENE_FLAG_ROBUST`` (as ``embreex``'s default).

    Raises :class:`Unavailable` where the library cannot be called.
    """

    def __init__(self, vertices: np.ndarray, indices: np.ndarray, *, robust: bool = True):
        lib = self.lib = library()
        dll = lib.dll
        #: Embree's version as the library reports it, e.g. "4.4.0", and the rays a packet holds.
        self.version, self.width = lib.version_text, WIDTH
        device = dll.rtcNewDevice(None)
        if not device:
            raise RuntimeError(f"rtcNewDevice failed (error {dll.rtcGetDeviceError(None)})")
        scene = dll.rtcNewScene(device)
        self._finalizer = weakref.finalize(self, _release, dll, scene, device)
        self._finalizer.atexit = False  # at exit the process's memory goes anyway: no release while Embree's threads wind down
        _check(lib, device, "rtcNewScene")
        dll.rtcSetSceneFlags(scene, _SCENE_FLAG_ROBUST if robust else 0)
        dll.rtcSetSceneBuildQuality(scene, _BUILD_QUALITY_MEDIUM)
        if len(indices):
            geometry = dll.rtcNewGeometry(device, _GEOMETRY_TYPE_TRIANGLE)
            _check(lib, device, "rtcNewGeometry")
            v = dll.rtcSetNewGeometryBuffer(geometry, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, 16, len(vertices))
            i = dll.rtcSetNewGeometryBuffer(geometry, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, 12, len(indices))
            _check(lib, device, "rtcSetNewGeometryBuffer")
            padded = np.ctypeslib.as_array((ctypes.c_float * (4 * len(vertices))).from_address(v)).reshape(-1, 4)
            padded[:, :3], padded[:, 3] = vertices, 0.0
            np.ctypeslib.as_array((ctypes.c_uint32 * (3 * len(indices))).from_address(i)).reshape(-1, 3)[:] = indices
            dll.rtcCommitGeometry(geometry)
            dll.rtcAttachGeometry(scene, geometry)
            dll.rtcReleaseGeometry(geometry)  # the scene holds it now
        dll.rtcCommitScene(scene)
        _check(lib, device, "rtcCommitScene")
        self.handle = int(scene)
        self._occluded, self._intersect = lib.address["rtcOccluded8"], lib.address["rtcIntersect8"]
        self._coherent, self._incoherent = _arguments(True), _arguments(False)

    def _flags(self, d: np.ndarray) -> int:
        """The query arguments' address: incoherent, for every ray set (:data:`COHERENT_PACKETS` says why)."""
        return (self._coherent if COHERENT_PACKETS else self._incoherent).ctypes.data

    def occluded(self, o: np.ndarray, d: np.ndarray, t, out: np.ndarray, kind: int) -> np.ndarray:
        """Occlusion of the rays ``o + s d``, ``s`` in ``[0, t]``, written into ``out`` as ``kind`` says (:data:`CODES`, :data:`ESCAPED`, :data:`BLOCKED`); returns ``out``.

        ``o`` float32 (N, 3) and ``d`` float32 (N, 3) or (1, 3), any strides
        (a broadcast row too); ``t`` float32 (N,) or a float32 scalar (one
        tfar for all); ``out`` int32, float32 or bool (N,) to match ``kind``.
        The rays are as :func:`reference.embree_rays` prepares them: nothing
        but their layout is checked.
        """
        n = len(o)
        if n == 0:
            return out
        t = np.asarray(t, dtype=np.float32)
        _occluded_kernel(self._occluded, self.handle, self._flags(d), n,
                         *_float_rows(o), *_float_rows(d), *_float_column(t, n), *_output(out, n, kind), kind)  # fmt: skip
        return out

    def intersect(self, o: np.ndarray, d: np.ndarray, t: np.ndarray, prim: np.ndarray | None = None, normal: np.ndarray | None = None) -> np.ndarray:
        """The closest hit along each ray ``o + s d`` with ``s`` in ``[0, t]``: its ``s`` written into ``t`` (a miss keeps its ``t``), and with ``prim`` (int32 (N,)) and ``normal`` (float32 (N, 3)) its primID (-1 on a miss) and unnormalised geometric normal (0 on a miss). Returns ``t``.

        ``t`` is a writable float32 (N,) array; the rest as :meth:`occluded`.
        """
        n = len(o)
        if n == 0:
            return t
        if (prim is None) != (normal is None):
            raise ValueError("give both prim and normal, or neither")
        hits = prim is not None
        prim_args = _output(prim, n, CODES) if hits else (0, 0)
        normal_args = _float_rows(normal, writable=True) if hits else (0, 0, 0)
        _intersect_kernel(self._intersect, self.handle, self._flags(d), n,
                          *_float_rows(o), *_float_rows(d), *_output(t, n, ESCAPED), *prim_args, *normal_args, HITS if hits else DISTANCE)  # fmt: skip
        return t

    def escaped_offset(self, points, normals, direction: np.ndarray, scale: float, out: np.ndarray) -> None:
        """Unbounded occlusion rays along the unit float32 ``direction`` (3,) from :func:`reference.offset_ray_origin` ``(points, normals, direction, scale=scale)``: ``out`` (float32 (N,)) gets 1 where a ray escapes, 0 where it is blocked.

        The origins are computed block by block inside the kernel that
        traces them, by the offset's own compiled code, so they are those
        of ``offset_ray_origin`` bit for bit and never go through memory;
        its input errors are raised as ``offset_ray_origin`` raises them.
        """
        if direction.shape != (3,) or direction.dtype != np.float32:
            raise ValueError(f"direction must be a float32 (3,) array, got {direction.dtype} {direction.shape}")
        p32, n, d, n_bits, d_bits, scale32 = offset_arguments(points, normals, direction, scale=scale)
        if len(out) != len(p32) or out.dtype != np.float32:
            raise ValueError(f"out must be float32 ({len(p32)},), got {out.dtype} {out.shape}")
        if len(p32) == 0:
            return
        direction = np.ascontiguousarray(direction)
        error = _escaped_offset_kernel(self._occluded, self.handle, self._flags(direction[None]),
                                       p32, n, d, n_bits, d_bits, scale32, direction.ctypes.data, _UNBOUNDED.ctypes.data, out)  # fmt: skip
        if error:
            raise ValueError(offset_error(error))


def _float_rows(a: np.ndarray, *, writable: bool = False) -> tuple[int, int, int]:
    """(address, row stride, column stride) of a float32 (N, 3) or (1, 3) array, strides in floats (a (1, 3) array's row stride 0: every ray reads its one row)."""
    if a.dtype != np.float32 or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"expected float32 (N, 3) rays, got {a.dtype} {a.shape}")
    if writable and not a.flags.writeable:
        raise ValueError("the output array must be writable")
    row, column = a.strides
    if row % 4 or column % 4:
        raise ValueError("ray arrays must be aligned to their float32 elements")
    return a.ctypes.data, (0 if a.shape[0] == 1 else row // 4), column // 4


def _float_column(t: np.ndarray, n: int) -> tuple[int, int]:
    """(address, stride in floats) of a float32 (n,) tfar, or of a scalar one every ray reads."""
    if t.ndim == 0:
        return t.ctypes.data, 0
    if t.shape != (n,) or t.strides[0] % 4:
        raise ValueError(f"tfar must be a float32 scalar or ({n},), got {t.shape}")
    return t.ctypes.data, t.strides[0] // 4


_OUTPUT_DTYPES = {CODES: np.int32, ESCAPED: np.float32, BLOCKED: np.bool_}
_UNBOUNDED = np.full(1, np.inf, np.float32)  # the tfar of every ray of Scene.escaped_offset (only read)


def _output(out: np.ndarray, n: int, kind: int) -> tuple[int, int]:
    """(address, stride in elements) of the writable (n,) output of ``kind``'s dtype."""
    if out.dtype != _OUTPUT_DTYPES[kind] or out.shape != (n,) or not out.flags.writeable:
        raise ValueError(f"the output must be a writable {np.dtype(_OUTPUT_DTYPES[kind]).name} ({n},) array, got {out.dtype} {out.shape}")
    return out.ctypes.data, out.strides[0] // out.itemsize


# -- compiled calls ------------------------------------------------------------------------------------------

_INTRINSICS = ("_call_packet", "_floats_at", "_ints_at", "_bytes_at")


def _install_intrinsics() -> None:
    """Numba's intrinsics the kernels call, made once (numba imported here, when Embree is first used) and put in this module's globals before any kernel compiles.

    ``_call_packet(function, valid, scene, rays, arguments)`` calls the C
    function at the address ``function`` (``rtcOccluded8``, ``rtcIntersect8``)
    with its pointer arguments given as integers; ``_floats_at``, ``_ints_at`` and ``_bytes_at`` make a typed
    pointer of an address. Addresses are int64 arguments, never constants
    in the code, so the kernels cache across processes.
    """
    if "_call_packet" in globals():
        return
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    byte_pointer = ir.IntType(8).as_pointer()

    def packet(typingctx, function, valid, scene, rays, arguments):
        if not all(isinstance(a, types.Integer) for a in (function, valid, scene, rays, arguments)):
            return None

        def codegen(context, builder, signature, args):
            prototype = ir.FunctionType(ir.VoidType(), [byte_pointer] * 4)  # (const int* valid, RTCScene, RTCRay8*, args*)
            callee = builder.inttoptr(args[0], prototype.as_pointer())
            builder.call(callee, [builder.inttoptr(a, byte_pointer) for a in args[1:]])
            return context.get_dummy_value()

        return types.void(function, valid, scene, rays, arguments), codegen

    def pointer_to(dtype):
        def typer(typingctx, address):
            if not isinstance(address, types.Integer):
                return None
            pointer = types.CPointer(dtype)

            def codegen(context, builder, signature, args):
                return builder.inttoptr(args[0], context.get_value_type(pointer))

            return pointer(address), codegen

        return typer

    def floats_at(typingctx, address):
        return pointer_to(types.float32)(typingctx, address)

    def ints_at(typingctx, address):
        return pointer_to(types.int32)(typingctx, address)

    def bytes_at(typingctx, address):
        return pointer_to(types.uint8)(typingctx, address)

    module = sys.modules[__name__].__dict__
    for name, typer in zip(_INTRINSICS, (packet, floats_at, ints_at, bytes_at)):
        typer.__name__ = name
        module[name] = intrinsic(typer)


# The kernels below call _call_packet, _floats_at, _ints_at and _bytes_at, which
# _install_intrinsics puts in this module's globals before any of them compiles.


@njit(nogil=True, cache=True, inline="always")
def _packet_buffers():  # pragma: no cover - compiled
    """Scratch for one packet (``RTCRayHit8``: 12 ray fields and 9 hit fields of :data:`WIDTH` lanes, and room for instPrimID) and its ``valid`` lanes, each aligned to 64 bytes: (floats, ints over the same bytes, address, valid, valid's address)."""
    raw = np.empty(24 * WIDTH + 16, np.float32)
    start = (np.int64(raw.ctypes.data) + 63) & ~np.int64(63)
    lead = (start - np.int64(raw.ctypes.data)) // 4
    floats = raw[lead : lead + 22 * WIDTH]
    valid_raw = np.empty(WIDTH + 16, np.int32)
    valid_start = (np.int64(valid_raw.ctypes.data) + 63) & ~np.int64(63)
    valid_lead = (valid_start - np.int64(valid_raw.ctypes.data)) // 4
    valid = valid_raw[valid_lead : valid_lead + WIDTH]
    return floats, floats.view(np.int32), start, valid, valid_start


@njit(nogil=True, cache=True, inline="always")
def _fill(floats, ints, valid, start, n, o, o_row, o_col, d, d_row, d_col, t, t_row):  # pragma: no cover - compiled
    """The packet of rays ``start ..`` (at most :data:`WIDTH`, ``n`` in all) read from float32 memory at ``o``, ``d``, ``t`` (typed pointers, strides in floats): origin, tnear 0, direction, time 0, tfar, mask all ones, id 0, flags 0 (as ``embreex`` sets them), a hit with no geometry, valid -1; lanes past ``n`` repeat the last ray, not valid. Returns the valid lanes."""
    lanes = min(WIDTH, n - start)
    for lane in range(WIDTH):  # a constant count: the loop unrolls
        i = start + min(lane, lanes - 1)
        floats[lane], floats[WIDTH + lane], floats[2 * WIDTH + lane] = o[i * o_row], o[i * o_row + o_col], o[i * o_row + 2 * o_col]
        floats[4 * WIDTH + lane], floats[5 * WIDTH + lane], floats[6 * WIDTH + lane] = d[i * d_row], d[i * d_row + d_col], d[i * d_row + 2 * d_col]
        floats[3 * WIDTH + lane], floats[7 * WIDTH + lane], floats[8 * WIDTH + lane] = 0.0, 0.0, t[i * t_row]
        ints[9 * WIDTH + lane], ints[10 * WIDTH + lane], ints[11 * WIDTH + lane] = -1, 0, 0
        ints[17 * WIDTH + lane], ints[18 * WIDTH + lane], ints[19 * WIDTH + lane] = -1, -1, -1  # primID, geomID, instID[0]: RTC_INVALID_GEOMETRY_ID
        valid[lane] = -1 if lane < lanes else 0
    return lanes


@njit(nogil=True, cache=True)
def _occluded_kernel(function, scene, arguments, n, o, o_row, o_col, d, d_row, d_col, t, t_row, out, out_row, kind):  # pragma: no cover - compiled
    """Occlusion of ``n`` rays read from float32 memory at the addresses ``o``, ``d``, ``t`` with the given strides (in floats), a packet a call of ``rtcOccluded8`` at ``function``; each answer written at ``out`` (stride ``out_row``) as ``kind`` says."""
    floats, ints, rays, valid, valid_at = _packet_buffers()
    op, dp, tp = _floats_at(o), _floats_at(d), _floats_at(t)
    codes, escaped, blocked = _ints_at(out), _floats_at(out), _bytes_at(out)
    for start in range(0, n, WIDTH):
        lanes = _fill(floats, ints, valid, start, n, op, o_row, o_col, dp, d_row, d_col, tp, t_row)
        _call_packet(function, valid_at, scene, rays, arguments)
        for lane in range(lanes):
            hit = floats[8 * WIDTH + lane] < 0.0  # Embree sets a blocked ray's tfar to -inf
            at = (start + lane) * out_row
            if kind == CODES:
                codes[at] = 0 if hit else -1
            elif kind == ESCAPED:
                escaped[at] = 0.0 if hit else 1.0
            else:
                blocked[at] = 1 if hit else 0


@njit(nogil=True, cache=True)
def _intersect_kernel(function, scene, arguments, n, o, o_row, o_col, d, d_row, d_col, t, t_row, prim, prim_row, ng, ng_row, ng_col, kind):  # pragma: no cover - compiled
    """Closest hits of ``n`` rays (read as :func:`_occluded_kernel` reads them, tfar from ``t``), a packet a call of ``rtcIntersect8`` at ``function``: each hit's tfar written back at ``t`` (a miss keeps its own), and with ``kind`` :data:`HITS` its primID (-1 on a miss) at ``prim`` and its Ng (0 on a miss) at ``ng``."""
    floats, ints, rays, valid, valid_at = _packet_buffers()
    op, dp, tp = _floats_at(o), _floats_at(d), _floats_at(t)
    prims, normals = _ints_at(prim), _floats_at(ng)
    for start in range(0, n, WIDTH):
        lanes = _fill(floats, ints, valid, start, n, op, o_row, o_col, dp, d_row, d_col, tp, t_row)
        _call_packet(function, valid_at, scene, rays, arguments)
        for lane in range(lanes):
            i = start + lane
            tp[i * t_row] = floats[8 * WIDTH + lane]
            if kind == HITS:
                missed = ints[18 * WIDTH + lane] == -1  # geomID still RTC_INVALID_GEOMETRY_ID
                prims[i * prim_row] = -1 if missed else ints[17 * WIDTH + lane]
                for axis in range(3):
                    normals[i * ng_row + axis * ng_col] = 0.0 if missed else floats[(12 + axis) * WIDTH + lane]


@njit(nogil=True, cache=True, error_model="numpy")
def _escaped_offset_kernel(function, scene, arguments, p32, normals, directions, normal_bits, direction_bits, scale, direction, tfar, out):  # pragma: no cover - compiled
    """:meth:`Scene.escaped_offset`: blocks of :data:`_OFFSET_BLOCK` rays offset by :func:`reference.ray_offset.offset_rows` into scratch and traced from it along the float32 xyz at the address ``direction`` up to the float32 at ``tfar``, 1.0 into ``out`` where a ray escapes; 0, or the offset's error code (the first that applies over every block: the smallest), with nothing traced after it.

    The shared direction and tfar are read through typed pointers from the
    caller's arrays, which the caller holds: numba frees an array the kernel
    allocates after its last use as an array, pointers to it or not.
    """
    floats, ints, rays, valid, valid_at = _packet_buffers()
    origin_bits = np.empty((_OFFSET_BLOCK, 3), np.int32)
    origins = origin_bits.reshape(-1).view(np.float32)  # flat, as _fill reads it
    shared, unbounded = _floats_at(direction), _floats_at(tfar)
    shared_normal = normals.shape[0] == 1
    error = 0
    for block in range(0, p32.shape[0], _OFFSET_BLOCK):
        stop = min(block + _OFFSET_BLOCK, p32.shape[0])
        rows = stop - block
        if shared_normal:
            code = offset_rows(p32[block:stop], normals, directions, normal_bits, direction_bits, scale, origin_bits[:rows])
        else:
            code = offset_rows(p32[block:stop], normals[block:stop], directions, normal_bits[block:stop], direction_bits, scale, origin_bits[:rows])
        if code:
            error = code if error == 0 else min(error, code)
        if error:
            continue
        for start in range(0, rows, WIDTH):
            lanes = _fill(floats, ints, valid, start, rows, origins, 3, 1, shared, 0, 1, unbounded, 0)
            _call_packet(function, valid_at, scene, rays, arguments)
            for lane in range(lanes):
                out[block + start + lane] = 0.0 if floats[8 * WIDTH + lane] < 0.0 else 1.0
    return error
