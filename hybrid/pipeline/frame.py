"""What every pass of one run shares: the scene, the seed, and the GL context, opened only if needed."""

from functools import cached_property

import numpy as np

from ..scene.transforms import normalize


class Frame:
    """The run-wide context handed to each pass's ``execute``.

    The GL context and the scene's vertex buffer are created on first use,
    so a plan without GL passes (truth only, or a test with fake passes)
    never opens one.
    """

    def __init__(self, scene, *, seed=0):
        self.scene = scene
        self.seed = seed
        self._gl_objects = {}

    def fork(self, scene):
        """A frame of ``scene`` with this one's seed and its own GL objects (a pass that renders from another camera)."""
        return Frame(scene, seed=self.seed)

    def gl_object(self, owner, key, create):
        """A GL object (texture, framebuffer) of pass ``owner``, made once by ``create()`` and reused by its repeats.

        Objects are keyed by their owner's name: two passes never share a
        render target, even when both ask for the same size.
        """
        slot = (owner.name, key)
        if slot not in self._gl_objects:
            self._gl_objects[slot] = create()
        return self._gl_objects[slot]

    @cached_property
    def gl(self):
        from ..raster.gl import create_context

        return create_context()

    @property
    def open_gl(self):
        """The GL context if a pass has opened it, else None (so timing finishes GL work only where there is some)."""
        return self.__dict__.get("gl")

    @cached_property
    def trace_scene(self):
        """The scene's triangles in Embree, built once per run for every truth pass."""
        from reference import TraceScene

        return TraceScene(*self.scene.triangles())

    def triangle_buffer(self, casters="all"):
        """The scene's triangles, unindexed, as interleaved float32 (position, face normal, opacity) per vertex.

        ``casters`` picks the triangles: ``"all"`` (in the order of
        ``Scene.triangles``, so a primitive's index is its face's), or only
        the ``"opaque"`` (opacity 1) or ``"translucent"`` ones. Made once each.
        """

        def create():
            vertices, faces = self.scene.triangles()
            opacity = self.scene.triangle_opacity()
            keep = {"all": slice(None), "opaque": opacity >= 1.0, "translucent": opacity < 1.0}[casters]
            corners = vertices[faces[keep]]  # (F, 3, 3)
            with np.errstate(invalid="ignore", divide="ignore"):
                face_normals = normalize(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]))
            face_normals = np.nan_to_num(face_normals)  # degenerate triangles rasterise to nothing anyway
            normals = np.repeat(face_normals[:, None, :], 3, axis=1)
            alpha = np.repeat(opacity[keep][:, None, None], 3, axis=1)
            interleaved = np.concatenate([corners, normals, alpha], axis=-1).astype(np.float32)
            return self.gl.buffer(interleaved.tobytes()) if len(interleaved) else None

        return self._shared(("triangle_buffer", casters), create)

    def triangle_vao(self, program, casters="all"):
        """A vertex array drawing the scene's ``casters`` (:meth:`triangle_buffer`) with ``program`` (inputs in_position, in_normal, in_opacity), made once per program; None where there are no such triangles."""

        def create():
            buffer = self.triangle_buffer(casters)
            if buffer is None:
                return None
            attributes = {"in_position": ("3f", "12x"), "in_normal": ("3f", "12x"), "in_opacity": ("1f", "4x")}  # (read, skipped)
            names = [name for name in attributes if name in program]
            layout = " ".join(attributes[n][0 if n in names else 1] for n in attributes)
            return self.gl.vertex_array(program, [(buffer, layout, *names)])

        return self._shared(("triangles", casters, id(program)), create)

    def fullscreen_vao(self, program):
        """A buffer-less vertex array for a full-screen triangle (shaders/fullscreen.glsl), made once per program."""
        return self._shared(("fullscreen", id(program)), lambda: self.gl.vertex_array(program, []))

    def _shared(self, key, create):
        """Vertex arrays: read-only views of the scene's buffer, safe to share between passes."""
        if key not in self._gl_objects:
            self._gl_objects[key] = create()
        return self._gl_objects[key]
