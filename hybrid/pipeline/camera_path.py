"""Temporal stability: a shadow-map technique along a camera path, and its flicker.

A moving camera refits the shadow maps every frame; where a fit moves by a
fraction of a texel, or changes its size, the map samples the scene at
other points and shadow edges crawl: *shimmer*. To measure it apart from
everything else, the maps made for each camera of the path are looked up at
the same world points, those the scene's own camera sees, whose truth does
not change. Per pair of consecutive frames the *flicker* is the share of
those receivers whose visibility changed; the path's flicker is their sum.
Beside it, each frame's misclassified share against the truth, so that a
stable fit is not mistaken for a good one.

A path is keyframes of (eye, target), interpolated linearly over ``frames``
frames (:class:`hybrid.scene.model.CameraPath`, the scene file's
``[camera_path]``).
"""

from dataclasses import replace

import numpy as np

from .. import names
from ..raster.gbuffer import GBufferPass
from .frame import Frame
from .graph import run_pass


def along_path(frame, technique, light, path, textures, mask, truth):
    """The flicker of ``technique`` (a shadow-map family member) for ``light`` along ``path``, and each frame's error.

    ``frame`` is the analysis' own (the scene's camera), ``textures`` its
    G-buffer textures, ``mask`` the light's receivers there and ``truth``
    their ray-traced visibility (bool, lit): the fixed points every frame's
    maps are looked up at. Returns a dict: ``flicker`` (per pair of frames,
    the share of receivers whose visibility changed), ``flicker_total``
    (their sum), ``misclassified`` (per frame, against the truth),
    ``frames``, ``receivers`` and ``flips`` (per pixel, the pairs of frames
    where it changed: an (H, W) float32 image).
    """
    from ..techniques.shadow_maps.family import ShadowLookupPass, ShadowMapFitPass, ShadowMapRenderPass

    scene = frame.scene
    moving = Frame(scene)  # its own G-buffer and maps, for each frame's camera
    fit, render = ShadowMapFitPass(technique, light), ShadowMapRenderPass(technique, light)
    visibilities = []
    for camera in path.cameras(scene.camera):
        moving.scene = replace(scene, camera=camera)
        gbuffer = run_pass(GBufferPass(), moving, {})
        frusta = run_pass(fit, moving, gbuffer)[fit.outputs[0]]
        maps = run_pass(render, moving, {render.inputs[0]: frusta})[render.outputs[0]]
        lookup = ShadowLookupPass(technique, light, split_camera=camera)
        looked_up = run_pass(lookup, frame, {names.TEXTURES: textures, lookup.inputs[1]: maps})
        visibilities.append(looked_up[lookup.outputs[0]][mask] >= 0.5)
    lit = np.array(visibilities)
    changed = lit[1:] != lit[:-1]
    flicker = changed.mean(axis=1) if mask.any() else np.zeros(len(lit) - 1)
    flips = np.zeros(mask.shape, np.float32)
    flips[mask] = changed.sum(axis=0)
    return {
        "flips": flips,
        "frames": len(lit),
        "receivers": int(mask.sum()),
        "flicker": flicker.tolist(),
        "flicker_total": float(flicker.sum()),
        "misclassified": (lit != truth).mean(axis=1).tolist() if mask.any() else [0.0] * len(lit),
    }
