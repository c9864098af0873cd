"""The one grammar of resource names: ``subject[:light].what``.

Every resource of the pass graph, every EXR layer, every metrics.json result
key and every pass is named here and nowhere else:

====================================  =========================================
name                                  meaning
====================================  =========================================
``gbuffer.position``                  a scene-wide resource (subject ``gbuffer``)
``shadow_map:sun.visibility``         a producer's result for one light
``shadow_map:sun``                    a result key (metrics.json ``results``)
``truth:sun.visibility``              the truth of one light
``light:sun.receivers``               the pixels one light can reach
``truth.ao.cosine.stderr``            the AO truth of one definition
``ssao.ao``                           a producer's AO result
====================================  =========================================

``subject`` may contain dots (``truth.ao.cosine``); ``light`` may not (scene
files restrict light names to letters, digits, ``_`` and ``-``), and
``what`` is the part after the last dot. :func:`parse` inverts
:func:`resource`; :func:`file_stem` gives the name a file on disk takes.
"""

from dataclasses import dataclass

GBUFFER = "gbuffer"
TRUTH = "truth"
LIGHT = "light"
AO_TRUTH = "truth.ao"  # the classic AO truth; other definitions add a suffix (see hybrid.core.results.Definition)
AO = "ao"  # subject of AO analysis resources that belong to no producer (the halo region)


@dataclass(frozen=True)
class Name:
    subject: str
    what: str | None = None
    light: str | None = None

    def __str__(self):
        key = f"{self.subject}:{self.light}" if self.light is not None else self.subject
        return key if self.what is None else f"{key}.{self.what}"

    @property
    def key(self):
        """The result key this name belongs to: ``subject[:light]``."""
        return result_key(self.subject, self.light)


def resource(subject, what, light=None):
    """``resource('shadow_map', 'visibility', 'sun')`` -> ``'shadow_map:sun.visibility'``."""
    return str(Name(subject, what, light))


def result_key(subject, light=None):
    """``result_key('shadow_map', 'sun')`` -> ``'shadow_map:sun'``; without a light, the subject."""
    return str(Name(subject, None, light))


def parse(text):
    """The :class:`Name` of ``text``: a resource (``a:b.c``) or a result key (``a:b``, ``a``)."""
    subject, colon, rest = text.partition(":")
    if colon:
        light, dot, what = rest.partition(".")
        return Name(subject, what if dot else None, light)
    subject, dot, what = text.rpartition(".")
    return Name(subject, what) if dot else Name(text)


def file_stem(text):
    """A name as a file name stem: ``shadow_map:sun.d`` -> ``shadow_map-sun.d``."""
    return text.replace(":", "-")


# The G-buffer (hybrid.raster.gbuffer writes them; every comparison reads them).
POSITION = resource(GBUFFER, "position")
NORMAL = resource(GBUFFER, "normal")
DEPTH = resource(GBUFFER, "depth")
COVERAGE = resource(GBUFFER, "coverage")
TRIANGLE = resource(GBUFFER, "triangle")
TEXTURES = resource(GBUFFER, "textures")  # the G-buffer left on the GPU, for screen-space passes
PRIMARY_AGREEMENT = resource(GBUFFER, "primary_agreement")
SAME_PLANE = resource(GBUFFER, "same_plane")  # (4, H, W) bool: screen neighbours on the pixel's plane (measured d)


def receivers(light):
    """``light:<name>.receivers``: the pixels ``light`` can reach."""
    return resource(LIGHT, "receivers", light)


def sampling_geometry(light):
    """``light:<name>.sampling_geometry``: what the sampling-error metric d needs of ``light``'s receivers apart from the map."""
    return resource(LIGHT, "sampling_geometry", light)


def is_truth(text):
    """True for a source, result key or resource of the truth: ``truth``, ``truth:sun``, ``truth.ao.cosine``."""
    return text.partition(":")[0].split(".")[0] == TRUTH


def truth_visibility(light):
    """``truth:<name>.visibility``: the ray-traced visibility of ``light``."""
    return resource(TRUTH, "visibility", light)


def truth_occluder_distance(light):
    """``truth:<name>.occluder_distance``: how far each shadowed receiver's shadow ray runs to its first occluder."""
    return resource(TRUTH, "occluder_distance", light)


def truth_occluder(light):
    """``truth:<name>.occluder``: the scene mesh that first blocks each shadowed receiver's shadow ray, -1 where none."""
    return resource(TRUTH, "occluder", light)


def truth_occluder_thickness(light):
    """``truth:<name>.occluder_thickness``: the first occluder's local thickness where each shadowed receiver's shadow ray crosses it."""
    return resource(TRUTH, "occluder_thickness", light)


def truth_displaced(light):
    """``truth:<name>.displaced``: the binary visibility of ``light`` from each receiver moved by a ladder of bias offsets."""
    return resource(TRUTH, "displaced", light)


#: Subject of the transmittance truth through translucent casters (one per point-like light).
TRANSMITTANCE_TRUTH = "truth.transmittance"


def truth_transmittance(light):
    """``truth.transmittance:<name>.visibility``: the ray-traced fraction of ``light`` that passes the translucent casters."""
    return resource(TRANSMITTANCE_TRUTH, "visibility", light)


def image(subject):
    """``<subject>.image``: the shaded preview of a producer or a truth."""
    return resource(subject, "image")
