"""Split positions of parallel-split shadow maps (Zhang, Sun, Xu, Lo, "Parallel-Split
Shadow Maps for Large-scale Virtual Environments", VRCIA 2006).

For m splits of the view depth range [n, f], i = 0..m:

    C_uni(i) = n + (f - n) * i / m
    C_log(i) = n * (f / n) ** (i / m)
    C(i)     = lambda * C_log(i) + (1 - lambda) * C_uni(i)      ("practical")

The logarithmic scheme gives every split the same ratio far/near, which makes
the perspective aliasing factor the same in each; the uniform scheme wastes
resolution near the eye; the practical scheme blends them.
"""

import numpy as np

SCHEMES = ("uniform", "log", "practical")


def uniform_splits(near, far, m):
    """C_uni(i), i = 0..m, float64."""
    return near + (far - near) * np.arange(m + 1) / m


def log_splits(near, far, m):
    """C_log(i), i = 0..m, float64; computed in log space so that tiny n/f stays finite."""
    return np.exp(np.log(near) + (np.log(far) - np.log(near)) * np.arange(m + 1) / m)


def split_positions(near, far, m, scheme="practical", lam=0.5):
    """The m+1 split depths of [near, far] under ``scheme``; exact at both ends."""
    if not (0 < near < far and np.isfinite(far)):
        raise ValueError(f"split range needs 0 < near < far < inf, got near={near}, far={far}")
    if m < 1:
        raise ValueError(f"need at least one split, got {m}")
    if scheme not in SCHEMES:
        raise ValueError(f"unknown split scheme '{scheme}' (known: {', '.join(SCHEMES)})")
    if not 0.0 <= lam <= 1.0:
        raise ValueError(f"split lambda must lie in [0, 1], got {lam}")
    weight = {"uniform": 0.0, "log": 1.0, "practical": lam}[scheme]
    positions = weight * log_splits(near, far, m) + (1.0 - weight) * uniform_splits(near, far, m)
    positions[0], positions[-1] = near, far  # no rounding at the ends
    return np.maximum.accumulate(positions)  # a blend of two monotone sequences is monotone; keep it so under rounding
