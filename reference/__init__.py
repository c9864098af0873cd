"""Ray-traced ground truth for the ``hybrid`` toolkit, computed with Embree.

A pure numerical package: triangles, query points, normals and lights go in,
numpy arrays come out. It never imports ``hybrid`` or an OpenGL binding, so it
runs without a GL context.

Modules
-------
ray_offset
    Robust secondary-ray origins (Waechter & Binder, Ray Tracing Gems ch. 6).
embree_scene
    :class:`TraceScene`, a triangle mesh with threaded Embree queries.
embree_calls
    Embree 4's own calls (packets of 8 from compiled loops) on the library
    embreex ships: what :class:`TraceScene` traces with, embreex the fallback.
visibility
    Binary hard-shadow truth for directional and point lights.
primary
    Closest hits of camera rays, to validate the raster G-buffer.
ambient_occlusion
    Hemisphere-sampled ambient occlusion with per-point standard errors.
area_light
    Soft shadows: an area light's visible fraction and shadowed irradiance.
transmittance
    Translucent-shadow truth: the product of (1 - opacity) over every surface crossed.
replicates
    Randomised QMC with independent replicates: the error bars both share.
"""

from .ambient_occlusion import REPLICATES, AOEstimate, adaptive_ambient_occlusion, ambient_occlusion, ambient_occlusion_rays, ambient_occlusion_set
from .area_light import AreaLightEstimate, AreaLightGeometry, adaptive_area_light_visibility, area_light_visibility
from .embree_scene import TraceScene, embree_rays
from .primary import primary_hits
from .ray_offset import offset_ray_origin
from .transmittance import transmittance
from .visibility import directional_visibility, point_visibility

__all__ = [
    "AreaLightEstimate",
    "AreaLightGeometry",
    "adaptive_area_light_visibility",
    "area_light_visibility",
    "REPLICATES",
    "AOEstimate",
    "TraceScene",
    "adaptive_ambient_occlusion",
    "ambient_occlusion_rays",
    "ambient_occlusion_set",
    "ambient_occlusion",
    "directional_visibility",
    "embree_rays",
    "offset_ray_origin",
    "point_visibility",
    "primary_hits",
    "transmittance",
]
