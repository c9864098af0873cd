"""Ray-traced ambient occlusion at the G-buffer's own points (:mod:`reference.ambient_occlusion`).

One :class:`AOTruthPass` traces every AO definition (weighting, falloff,
radius) the analysis compares with from one set of rays, sampled as
:class:`TruthSampling` says: by default adaptively, each pixel's count
chosen by a pilot for a standard error of about the tolerance under every
definition. The sampling is set once for the whole analysis (:meth:`TruthSampling.from_values`: a scene's ``[truth]``
table, then the command line's or the API's values).
"""

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from reference import REPLICATES, ambient_occlusion_set

from ..core import names
from ..core.graph import METRICS, Accounting, Pass
from .pooled_error import pooled_stderr


#: The most rays a pixel of the AO truth takes. The rays of a pixel are built and traced as one batch
#: (reference.ambient_occlusion), some 40 bytes each, so this bounds the batch at 40 MiB; a standard
#: error of 0.001 needs at most 250,000. Past it the sampling is refused before any ray is traced.
MAX_SAMPLES = 1 << 20
BYTES_PER_RAY = 40
#: Replicates of each pixel's estimate (reference.ambient_occlusion's ``replicates``). Fewer, larger
#: replicates keep more of the point set's convergence (the mean of R shifted lattices of n/R points has
#: about sqrt(R) times the variance of one of n): against the closed form under a sphere, 256 rays a
#: point, 4 replicates erred 24-27% less than 16 (tests/test_ambient_occlusion_truth.py). A pixel's own
#: error bar from few replicates is a noisy one (R - 1 degrees of freedom), so the pass reports it
#: pooled over its same-surface neighbours (hybrid.truth.pooled_error): with 8, 99.4-99.7% of pixels lie
#: within 3 of them at 256 rays and 98.9-99.2% at tolerance 0.02 (there, 4 left 96-97%: as often as one
#: pixel in eight, 4 shifted lattices give the very same fraction, a spread of 0).
TRUTH_REPLICATES = 8


@dataclass(frozen=True)
class TruthSampling:
    """How the AO truth samples (:mod:`reference.ambient_occlusion`).

    Adaptive by default: a pilot decides each pixel's ray count for a
    standard error of about ``tolerance``, between ``min_samples`` and
    ``max_samples``; ``samples`` > 0 traces that fixed count everywhere
    instead. Counts are multiples of the ``TRUTH_REPLICATES`` replicates whose
    spread is the standard error (pooled over neighbours:
    :mod:`hybrid.truth.pooled_error`); the pilot's 32 rays are ``REPLICATES``
    replicates of 2. ``sequence`` is the point set every replicate shifts
    (:func:`reference.replicates.point_set`): the rank-1 ``lattice`` by
    default, which errs least at equal rays. ``seed`` seeds the truth alone (-1: the analysis seed,
    which also seeds the techniques' noise): a new truth seed draws a new
    truth of an unchanged technique, over the same counts and regions (the
    pilot's seed is fixed: :func:`reference.replicates.pilot_stream`).
    """

    tolerance: float = 0.01
    min_samples: int = 32
    max_samples: int = 2048
    samples: int = 0
    sequence: str = "lattice"
    seed: int = -1

    def __post_init__(self):
        if not 0.0 < self.tolerance <= 1.0:
            raise ValueError(f"tolerance must be in (0, 1], got {self.tolerance}")
        if not REPLICATES <= self.min_samples <= self.max_samples:
            raise ValueError(f"need {REPLICATES} <= min_samples ({self.min_samples}) <= max_samples ({self.max_samples})")
        if self.samples < 0 or self.samples % TRUTH_REPLICATES:
            raise ValueError(f"samples must be 0 (adaptive) or a multiple of {TRUTH_REPLICATES}, got {self.samples}")
        for key in ("max_samples", "samples"):
            if getattr(self, key) > MAX_SAMPLES:
                raise ValueError(f"{key} must be at most {MAX_SAMPLES} rays a pixel (a pixel's rays are traced together: {getattr(self, key)} take "
                                 f"{getattr(self, key) * BYTES_PER_RAY / 2**30:.0f} GiB), got {getattr(self, key)}")
        if self.sequence not in ("lattice", "sobol", "stratified"):
            raise ValueError(f"sequence must be lattice, sobol or stratified, got '{self.sequence}'")
        if self.seed < -1:
            raise ValueError(f"seed must be -1 (the analysis's) or a seed >= 0, got {self.seed}")

    @classmethod
    def from_values(cls, values=None, *, base=None):
        """The sampling of typed ``values`` ``{option: value}`` over ``base`` (a mapping, e.g. a scene's ``[truth]``, or a sampling).

        The one place an option's name, type and limits are checked (its
        limits in ``__post_init__``): the command line's texts, a scene's or
        a sweep file's TOML table and the API's arguments all come here as
        values, never as text. A ValueError names the option.
        """
        merged = {**(asdict(base) if isinstance(base, cls) else dict(base or {})), **dict(values or {})}
        kinds = {f.name: type(f.default) for f in fields(cls)}
        for key, value in merged.items():
            if key not in kinds:
                raise ValueError(f"{key}: not an option of the truth's sampling (known: {', '.join(kinds)})")
            allowed = (int, float) if kinds[key] is float else kinds[key]
            if isinstance(value, bool) or not isinstance(value, allowed):
                raise ValueError(f"{key}: {value!r} is not of type {kinds[key].__name__}")
        return cls(**{key: kinds[key](value) for key, value in merged.items()})


class AOTruthPass(Pass):
    """Ray-traced AO of every definition the analysis compares with, from one set of rays, with standard errors.

    The analysis adds each definition as a comparison asks for it
    (:meth:`add`); the pass traces once for all of them
    (:func:`reference.ambient_occlusion_set`) and writes each definition's
    layers under its own subject (``truth.ao.cosine.ao``, ...). Its name
    names the set, so a sweep reuses it only for the same definitions.
    """

    WHAT = ("ao", "stderr", "spread", "samples", "selection")
    accounting = Accounting.TRUTH  # depends on the scene and seed only: a sweep traces it once
    inputs = (names.POSITION, names.NORMAL, names.COVERAGE)

    def __init__(self, sampling, seed):
        self.definitions, self.sampling, self.seed = [], sampling, seed
        self.result = names.AO_TRUTH

    def add(self, definition):
        """Trace ``definition`` too; its resources (ao, stderr, spread, samples, selection)."""
        if definition not in self.definitions:
            self.definitions.append(definition)
        return tuple(names.resource(definition.truth, what) for what in self.WHAT)

    @property
    def name(self):
        return f"{names.AO_TRUTH}.trace[" + ",".join(sorted(d.truth for d in self.definitions)) + "]"

    @property
    def outputs(self):
        return tuple(names.resource(d.truth, what) for d in self.definitions for what in self.WHAT)

    @property
    def description(self):
        sampling = self.sampling
        count = f"{sampling.samples} rays" if sampling.samples else f"a pilot's count for stderr {sampling.tolerance:g}, at most {sampling.max_samples} rays"
        listed = ", ".join(f"{d.weighting}/{d.falloff}/r {d.radius:g}" for d in self.definitions)
        return f"trace AO rays once for {listed}: {count} (Embree)"

    def options(self):
        return {**asdict(self.sampling), "seed": self.seed, "definitions": [asdict(d) for d in self.definitions]}

    def execute(self, frame, inputs):
        coverage = inputs[names.COVERAGE]
        points, normals = inputs[names.POSITION][coverage], inputs[names.NORMAL][coverage]
        sampling = self.sampling
        estimates = ambient_occlusion_set(
            frame.trace_scene, points, normals, [(d.weighting, d.falloff, d.radius) for d in self.definitions],
            samples=sampling.samples, tolerance=sampling.tolerance, min_samples=sampling.min_samples,
            max_samples=sampling.max_samples, sequence=sampling.sequence, seed=self.seed, selection=True, replicates=TRUTH_REPLICATES,
        )  # fmt: skip
        layers, metrics = {}, {}
        own = np.array([estimate.stderr for estimate in estimates])  # (definitions, pixels): one neighbourhood for all
        pooled = pooled_stderr(own, estimates[0].samples, coverage, inputs[names.POSITION], inputs[names.NORMAL], frame.scene.camera.eye)
        for definition, estimate, stderr in zip(self.definitions, estimates, pooled):
            estimate = replace(estimate, stderr=stderr)
            values_of = (estimate.ao, estimate.stderr, estimate.spread, estimate.samples, estimate.selection)
            for what, values, sky in zip(self.WHAT, values_of, (1.0, 0.0, 0.0, 0.0, 1.0)):
                layer = np.full(coverage.shape, sky, dtype=np.float32)
                layer[coverage] = values
                layers[names.resource(definition.truth, what)] = layer
            if estimate.samples.size:
                metrics[f"{definition.truth}.stderr_rms"] = float(np.sqrt(np.mean(estimate.stderr**2)))
            if definition == self.definitions[0]:
                metrics.update(_truth_metrics(estimate))
        return {**layers, METRICS: metrics}


def _truth_metrics(estimate):
    """Ray counts and the truth's own uncertainty (rays_per_s is added from the pass's timing)."""
    if not estimate.samples.size:
        return {"rays": 0}
    return {
        "rays": estimate.rays,
        "pilot_rays": estimate.pilot,
        "samples_mean": float(estimate.samples.mean()),
        "samples_max": int(estimate.samples.max()),
        "stderr_max": float(estimate.stderr.max()),
        "stderr_rms": float(np.sqrt(np.mean(estimate.stderr**2))),
    }
