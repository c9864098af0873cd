"""Parallel-split shadow maps (Zhang et al. 2006) for a directional light.

The view depth range [near, far] of the camera is cut at the split positions
of :mod:`.split_schemes`; each slice gets its own map, fitted tightly to
the receivers in that slice (to the slice's frustum corners where it holds
none). A pixel uses the map of its own slice, and d uses that map's texels.
With ``stabilize`` each slice's map is its bounding sphere moved in whole
texels (:func:`~hybrid.raster.light_space.fit_directional_stable`), so the
cascades do not shimmer as the camera moves (``hybrid.techniques.shadow_maps.camera_path``
measures the flicker).

Options: the family's (:class:`.family.ShadowMapOptions`, with
``size`` per split) and those of :class:`PSSMOptions`.
"""

from dataclasses import dataclass

import numpy as np

from ...raster.light_space import fit_directional, fit_directional_stable, frustum_slice_corners
from .family import MAX_SPLITS, ShadowMapFamily, ShadowMapOptions
from .split_schemes import SCHEMES, split_positions
from ..technique import check_one_of, option, register

DEPTH_RANGES = ("receivers", "camera")


@dataclass(frozen=True)
class PSSMOptions(ShadowMapOptions):
    size: int = option(1024, "texels per side of each split's map")
    splits: int = option(4, f"number of splits m, 1 to {MAX_SPLITS}")
    scheme: str = option("practical", "split scheme: uniform | log | practical")
    lambda_: float = option(0.5, "weight of the log scheme in 'practical' (0: uniform, 1: log)")
    depth_range: str = option("receivers", "range the splits divide: receivers (nearest to farthest visible) | camera (near to far plane)")
    stabilize: bool = option(False, "no shimmer as the camera moves: each split a bounding sphere moved in whole texels, splits over the camera's planes")

    def __post_init__(self):
        super().__post_init__()
        if not 1 <= self.splits <= MAX_SPLITS:
            raise ValueError(f"splits must be 1 to {MAX_SPLITS}, got {self.splits}")
        if self.scheme not in SCHEMES or not 0.0 <= self.lambda_ <= 1.0:
            raise ValueError(f"scheme must be one of {', '.join(SCHEMES)} and lambda_ in [0, 1]")
        check_one_of("depth_range", self.depth_range, DEPTH_RANGES)


@register
class PSSMTechnique(ShadowMapFamily):
    name = "pssm"
    description = "parallel-split shadow maps: one map per slice of the view frustum"
    order = 1
    light_kinds = ("directional",)
    Options = PSSMOptions

    @property
    def map_count(self):
        return self.options.splits

    def fit(self, frame, light, positions, coverage, depth):
        camera, options = frame.scene.camera, self.options
        # A stable fit may not follow what the camera happens to see: the splits divide its planes.
        near, far = split_range(camera, depth[coverage], "camera" if options.stabilize else options.depth_range)
        bounds = split_positions(near, far, options.splits, options.scheme, options.lambda_)
        frusta = []
        for near, far in zip(bounds[:-1], bounds[1:]):
            if options.stabilize:
                frusta.append(fit_directional_stable(light.direction, frustum_slice_corners(camera, near, far), frame.scene.bounds(), options.size))
                continue
            in_slice = coverage & (depth >= near) & (depth <= far)
            points = positions[in_slice] if in_slice.any() else frustum_slice_corners(camera, near, far)
            frusta.append(fit_directional(light.direction, points, frame.scene.bounds(), options.size))
        split_far = list(bounds[1:-1]) + [np.inf]
        return frusta, split_far

    def fitted_to(self, light):
        options = self.options
        if options.stabilize:
            return f"{options.splits} splits of the camera's near-to-far range ({options.scheme} scheme), each a bounding sphere moved in whole texels"
        span = "the visible receivers' nearest-to-farthest depths, measured each run" if options.depth_range == "receivers" else "the camera's near-to-far range"
        return f"{options.splits} splits of {span} ({options.scheme} scheme), each an orthographic square fitted to the receivers in its slice"


def split_range(camera, depths, depth_range):
    """The view-depth range [n, f] the splits divide.

    ``receivers`` (the default) takes the nearest and farthest visible
    receiver, clamped to the camera planes, as most engines do: splitting the
    full [near, far] of a camera whose scene ends well before ``far`` leaves
    some maps holding nothing. ``camera`` takes the camera's [near, far], as
    the first contract's formulas state them (docs/design.md, "Where this
    differs from the first contract").
    """
    if depth_range == "camera" or depths.size == 0:
        return camera.near, camera.far
    near = max(camera.near, float(depths.min()))
    far = min(camera.far, float(depths.max()))
    return (near, far) if far > near else (camera.near, camera.far)
