"""Result kinds: what a producer hands the comparison.

A producer (a built-in technique, and later a user's shader or a buffer from
a user's engine) renders and declares, for each thing it writes, one of these
kinds. The analysis attaches the one comparison registered for that kind
(:mod:`hybrid.compare`), so the comparison never knows who produced the
result, and a producer never imports the truth or the metrics.

==========================  ==================================================
kind                        what the producer writes
==========================  ==================================================
:class:`HardShadow`         ``<producer>:<light>.visibility`` (H, W) in [0, 1];
                            with ``texels=True`` also ``.texel`` (H, W, 2), the
                            shadow-map texel coordinates of each lookup,
                            ``.split`` (H, W), the map index, and ``.map``, an
                            object whose ``frusta[i].texel_world_size(points,
                            to_light)`` gives map i's texel size in world units
                            (what the sampling-error metric d needs); with
                            ``field_cell > 0`` (a march through a signed
                            distance field of cells that wide) also
                            ``.march_end`` (H, W): 0 the march reached the
                            light, 1 it entered a surface, 2 it ran out of
                            steps; ``.march_steps``, the steps it took;
                            ``.march_clearance``, the least field value it
                            sampled, in cells; ``.march_reach``, how far it got
                            along the shadow ray, in world units; and
                            ``.march_point`` and ``.march_origin`` (H, W, 3),
                            the sample that set its visibility and the point it
                            left from, and ``.march_travel``, how far it went
                            from there (what the distance-field error classes
                            need)
:class:`SoftShadow`         ``<producer>:<light>.visibility`` (H, W) in [0, 1]:
                            the visible fraction of an area light
:class:`Transmittance`      ``<producer>:<light>.visibility`` (H, W) in [0, 1]:
                            the fraction of a point-like light that reaches
                            a pixel through translucent casters
:class:`AmbientOcclusion`   ``<producer>.ao`` (H, W) in [0, 1] under a named
                            :class:`Definition`
==========================  ==================================================

Each kind belongs to one *effect* of a scene (:data:`EFFECTS`): the analysis
of a scene runs the producers of the effects it calls for.
"""

import math
from dataclasses import dataclass

from . import names

HARD_SHADOWS = "hard_shadows"
SOFT_SHADOWS = "soft_shadows"
AMBIENT_OCCLUSION = "ambient_occlusion"
TRANSLUCENT_SHADOWS = "translucent_shadows"
EFFECTS = (HARD_SHADOWS, SOFT_SHADOWS, AMBIENT_OCCLUSION, TRANSLUCENT_SHADOWS)
#: Each effect's headline error, lower better: what the summary ranks by and a sweep charts first.
HEADLINE_METRICS = {
    HARD_SHADOWS: "misclassified",
    SOFT_SHADOWS: "rmse_penumbra",  # the penumbra is where soft-shadow techniques differ
    AMBIENT_OCCLUSION: "rmse_occluded",  # the occluded pixels, where an AO error cannot hide among open ground
    TRANSLUCENT_SHADOWS: "mae",
}

DEFAULT_AO_RADIUS = 1.0
WEIGHTINGS = ("uniform", "cosine")
FALLOFFS = ("none", "linear", "quadratic")
# Screen-space AO kernels clamp their screen radius to this fraction of the
# image height (a shader define); the halo region uses the same reach.
SCREEN_RADIUS_LIMIT = 0.25


@dataclass(frozen=True)
class Definition:
    """What an AO value means: weighting (uniform | cosine), falloff (none | linear | quadratic), radius."""

    weighting: str = "uniform"
    falloff: str = "none"
    radius: float = DEFAULT_AO_RADIUS

    @classmethod
    def parse(cls, text, radius=DEFAULT_AO_RADIUS):
        """``"cosine"``, ``"uniform,quadratic"``, ``"cosine,none,2"`` -> a Definition (``radius`` where the text has none); ValueError naming what is wrong."""
        parts = [part.strip() for part in text.split(",")]
        if not 1 <= len(parts) <= 3 or parts[0] not in WEIGHTINGS or (len(parts) > 1 and parts[1] not in FALLOFFS):
            raise ValueError(f"{text}: expected WEIGHTING[,FALLOFF[,RADIUS]] with weighting {' | '.join(WEIGHTINGS)}, falloff {' | '.join(FALLOFFS)}")
        try:
            radius = float(parts[2]) if len(parts) == 3 else radius
        except ValueError:
            raise ValueError(f"{text}: radius '{parts[2]}' is not a number") from None
        if not radius > 0:
            raise ValueError(f"{text}: the radius must be positive")
        falloff = parts[1] if len(parts) > 1 else "none"
        if falloff != "none" and not math.isfinite(radius):  # a falloff is a share of the radius
            raise ValueError(f"{text}: falloff {falloff} needs a finite radius")
        return cls(parts[0], falloff, radius)

    def classic(self):
        """The classic definition at the same radius: uniform weighting, no falloff."""
        return Definition("uniform", "none", self.radius)

    @property
    def truth(self):
        """This definition's truth subject: ``truth.ao`` (classic), ``truth.ao.cosine``, ``truth.ao.uniform-quadratic-r2``."""
        parts = []
        if (self.weighting, self.falloff) != ("uniform", "none"):
            parts.append(self.weighting if self.falloff == "none" else f"{self.weighting}-{self.falloff}")
        if self.radius != DEFAULT_AO_RADIUS:
            parts.append(f"r{self.radius:g}")
        return ".".join([names.AO_TRUTH, "-".join(parts)]) if parts else names.AO_TRUTH


class PerLight:
    """What a result of one light has: its key ``producer:light`` and resources ``producer:light.what``."""

    @property
    def key(self):
        return names.result_key(self.producer, self.light)

    def resource(self, what):
        return names.resource(self.producer, what, self.light)

    @property
    def visibility(self):
        return self.resource("visibility")


@dataclass(frozen=True)
class HardShadow(PerLight):
    """Binary visibility of one light at every G-buffer pixel."""

    producer: str
    light: str
    texels: bool = False  # the producer also writes texel, split and map (see the module docstring)
    field_cell: float = 0.0  # > 0: the producer marched a distance field of cells this wide and writes the march layers (the module docstring)

    effect = HARD_SHADOWS

    def __post_init__(self):
        if not self.field_cell >= 0.0:
            raise ValueError(f"field_cell must be 0 or a cell's width, got {self.field_cell}")

    #: The layers a march through a distance field writes (``field_cell > 0``), by what they hold.
    MARCH = ("march_end", "march_steps", "march_clearance", "march_reach", "march_point", "march_origin", "march_travel")


@dataclass(frozen=True)
class AmbientOcclusion:
    """Ambient occlusion at every G-buffer pixel under ``definition``."""

    producer: str
    definition: Definition

    effect = AMBIENT_OCCLUSION

    @property
    def key(self):
        return names.result_key(self.producer)

    def resource(self, what):
        return names.resource(self.producer, what)

    @property
    def ao(self):
        return self.resource("ao")


@dataclass(frozen=True)
class SoftShadow(PerLight):
    """The visible fraction of an area light at every G-buffer pixel."""

    producer: str
    light: str

    effect = SOFT_SHADOWS


@dataclass(frozen=True)
class Transmittance(PerLight):
    """The fraction of a point-like light reaching every G-buffer pixel through translucent casters (opaque ones block it)."""

    producer: str
    light: str

    effect = TRANSLUCENT_SHADOWS
