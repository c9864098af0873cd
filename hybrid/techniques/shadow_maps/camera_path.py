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


def along_path(frame, path, mask, truth, look_up):
    """The flicker along ``path`` of what ``look_up(moving, camera)`` sees, and each frame's error.

    ``frame`` is the analysis' own (the scene's camera); ``look_up`` renders
    the technique for the frame ``moving`` (a fork of ``frame`` whose scene
    has that ``camera``) and returns its visibility at ``frame``'s own
    pixels, (H, W); ``mask`` marks the light's receivers there and
    ``truth`` their ray-traced visibility (bool, lit): the fixed points
    every frame's maps are looked up at. Returns a dict: ``flicker`` (per
    pair of frames, the share of receivers whose visibility changed),
    ``flicker_total`` (their sum), ``misclassified`` (per frame, against the
    truth), ``frames``, ``receivers`` and ``flips`` (per pixel, the pairs of
    frames where it changed: an (H, W) float32 image).
    """
    scene = frame.scene
    moving = frame.fork(scene)  # its own G-buffer and maps, for each frame's camera
    visibilities = []
    for camera in path.cameras(scene.camera):
        moving.scene = replace(scene, camera=camera)
        visibilities.append(look_up(moving, camera)[mask] >= 0.5)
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
