"""Errors a bias explains: the displacement of the truth that best matches a hard shadow's binary visibility.

A shadow map's normal or depth bias moves the point it looks up, so its
shadow is the truth *from a displaced point* (:mod:`hybrid.truth.displaced`):
translated toward the caster by a normal offset, cut short at contacts by a
depth offset. Those errors hug the shadow's boundary, where a threshold at
``edge_width`` pixels would call them edge aliasing, as if the map's texels
were too large; what fixes them is a smaller offset in world units (where
the bias is set in texels, as hybrid's maps set theirs, smaller texels give
that too).

:func:`fit` compares the technique's binary visibility (lit at 0.5) with
the truth from every rung of the ladder, in both families, and keeps the
rung that leaves the fewest receivers misclassified. It explains the
technique's errors when it removes at least :data:`EXPLAINED_GAIN` of them,
and more than :data:`NOISE_SIGMAS` times the square root of their count:
sampling errors (jaggies) fall on both sides of an edge, so any one
displacement fixes about as many as it breaks; its gain is a sum of +-1
terms, near 0 with a spread of about the root of the count, and the best of
the ladder's rungs should not pass for a bias by chance.

A shadow that is gone is not displaced. A caster thinner than a texel can
drop out of a map, and its whole shadow with it; a large enough depth
offset removes the same pixels, so the image alone does not tell them
apart. A bias cuts a shadow short or moves it; it leaves some of it. So the
receivers a caster (scene mesh) shadows take no part in the fit where the
technique keeps under :data:`KEPT_SHARE` of that caster's shadow: they stay
in the classes of the threshold. Nor is an offset past the ladder's end
a fit: if the last rung explains most, the shadows are gone near their
casters by more than any bias tried, as lost casters' are, and the call is
left to the threshold too. Checked on long-field (320x240): PSSM's errors
are fitted to a depth offset, and lowering its slope bias from 2 to 0.75
texels removes them (misclassified 2.7% -> 1.7%); the uniform map's fit ran
to the ladder's end, and lowering its bias changes little (7.3% -> 6.9%).
The receivers misclassified against the truth that the fitted displaced
truth gets right are the ones the bias explains.
"""

from dataclasses import dataclass

import numpy as np

from ..truth.displaced import FAMILIES

#: The share of its misclassified receivers the best displaced truth must get right to explain them.
EXPLAINED_GAIN = 0.25
#: ... and more than this many square roots of their count: what chance gives the best of the ladder's rungs.
NOISE_SIGMAS = 3.0
#: A caster whose shadow the technique keeps less of than this share is lost, not displaced.
KEPT_SHARE = 0.1


@dataclass(frozen=True)
class Displacement:
    """The fitted bias: its ``family`` ("normal" or "depth"), its ``offset`` in world units, and the (H, W) receivers it ``explained``."""

    family: str
    offset: float
    explained: np.ndarray


def fit(raster, truth, displaced, receivers, occluder=None):
    """The :class:`Displacement` that explains ``raster``'s errors against ``truth`` over ``receivers``, or None.

    ``displaced`` is the light's :class:`~hybrid.truth.displaced.DisplacedTruth`;
    ``occluder`` (H, W) the truth's first occluder mesh of each shadowed
    receiver (-1 elsewhere), for the casters whose shadow is lost.
    """
    lit = np.asarray(raster) >= 0.5
    wrong = receivers & (lit != (np.asarray(truth) >= 0.5))
    count = int(wrong.sum())
    if count == 0:
        return None
    fitted = receivers if occluder is None else receivers & ~lost_shadows(lit, occluder)
    agrees = (displaced.visibility >= 0.5) == lit  # (families, rungs, H, W)
    gain = (wrong & fitted).sum() - (fitted & ~agrees).sum(axis=(2, 3))
    family, rung = np.unravel_index(int(np.argmax(gain)), gain.shape)
    if rung == gain.shape[1] - 1 or gain[family, rung] < max(EXPLAINED_GAIN * count, NOISE_SIGMAS * np.sqrt(count)):
        return None
    return Displacement(FAMILIES[family], displaced.offset(rung), wrong & fitted & agrees[family, rung])


def lost_shadows(lit, occluder):
    """(H, W) bool: the receivers shadowed by a caster of which ``lit`` (the technique's binary visibility) keeps under :data:`KEPT_SHARE`."""
    shadowed = occluder >= 0
    if not shadowed.any():
        return shadowed
    meshes = occluder[shadowed]
    kept = np.bincount(meshes, weights=~lit[shadowed]) / np.maximum(np.bincount(meshes), 1)
    return shadowed & (kept[np.maximum(occluder, 0)] < KEPT_SHARE)
