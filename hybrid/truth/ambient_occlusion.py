"""Ray-traced ambient occlusion at the G-buffer's own points (:mod:`reference.ambient_occlusion`).

One :class:`AOTruthPass` per AO definition (weighting, falloff, radius) the
analysis compares with, sampled as :class:`TruthSampling` says: adaptively,
until each pixel's standard error is at most a tolerance. The sampling is
set once for the whole analysis (``--truth``, a scene's ``[truth]`` table).
"""

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from reference import adaptive_ambient_occlusion

from .. import names
from ..pipeline.graph import METRICS, Accounting, Pass


@dataclass(frozen=True)
class TruthSampling:
    """How the AO truth samples: adaptive, until a pixel's standard error is at most ``tolerance``.

    The defaults give a truth whose RMS standard error is about 0.008 on the
    built-in scenes (250 to 330 rays per pixel on average on pillars, 3 to 5 s
    per definition at 640x480 on 2 cores), so MAEs above about 0.013 (twice
    the noise floor sqrt(2/pi) * 0.008) are resolved: the techniques' MAEs on
    spot-room, long-field and corner-room are; pillars' (~0.007, mostly open
    ground) are not, its RMSEs are. Tighten ``tolerance`` (and raise
    ``max_samples``) for finer comparisons.
    """

    tolerance: float = 0.01
    min_samples: int = 32
    batch: int = 32
    max_samples: int = 2048
    sequence: str = "sobol"

    def __post_init__(self):
        if not 0.0 < self.tolerance <= 1.0:
            raise ValueError(f"tolerance must be in (0, 1], got {self.tolerance}")
        if not 1 <= self.min_samples <= self.max_samples or self.batch < 1:
            raise ValueError(f"need 1 <= min_samples ({self.min_samples}) <= max_samples ({self.max_samples}) and batch >= 1")
        if self.sequence not in ("sobol", "stratified"):
            raise ValueError(f"sequence must be sobol or stratified, got '{self.sequence}'")


DEFAULT_TRUTH = TruthSampling()


def parse_sampling(settings, *, base=None):
    """A :class:`TruthSampling` from ``base`` (a dict, e.g. a scene's ``[truth]``) updated by ``OPTION=VALUE`` texts."""
    known = {f.name: f for f in fields(TruthSampling)}
    values = dict(base or {})
    for text in settings:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or key not in known:
            raise ValueError(f"{text}: expected OPTION=VALUE with OPTION one of {', '.join(known)}")
        kind = type(known[key].default)
        try:
            values[key] = kind(raw.strip())
        except ValueError:
            raise ValueError(f"{text}: '{raw.strip()}' is not a valid {kind.__name__}") from None
    return replace(TruthSampling(), **values)


class AOTruthPass(Pass):
    """Ray-traced AO of one definition at every covered G-buffer point, with its standard error."""

    WHAT = ("ao", "stderr", "samples")
    accounting = Accounting.TRUTH  # depends on the scene and seed only: a sweep traces it once

    def __init__(self, definition, sampling, seed):
        self.definition, self.sampling, self.seed = definition, sampling, seed
        self.name = self.result = definition.truth
        d = definition
        self.description = (
            f"trace {d.weighting}-weighted AO rays, falloff {d.falloff}, radius {d.radius:g}, "
            f"until stderr <= {sampling.tolerance:g} or {sampling.max_samples} rays (Embree)"
        )
        self.inputs = (names.POSITION, names.NORMAL, names.COVERAGE)
        self.outputs = tuple(names.resource(self.name, what) for what in self.WHAT)

    def options(self):
        return {**asdict(self.definition), **asdict(self.sampling), "seed": self.seed}

    def execute(self, frame, inputs):
        coverage = inputs[names.COVERAGE]
        estimate = adaptive_ambient_occlusion(
            frame.trace_scene,
            inputs[names.POSITION][coverage],
            inputs[names.NORMAL][coverage],
            tolerance=self.sampling.tolerance,
            max_samples=self.sampling.max_samples,
            min_samples=self.sampling.min_samples,
            batch=self.sampling.batch,
            radius=self.definition.radius,
            weighting=self.definition.weighting,
            falloff=self.definition.falloff,
            sequence=self.sampling.sequence,
            seed=self.seed,
        )
        layers = {}
        for what, values, sky in zip(self.WHAT, (estimate.ao, estimate.stderr, estimate.samples), (1.0, 0.0, 0.0)):
            layer = np.full(coverage.shape, sky, dtype=np.float32)
            layer[coverage] = values
            layers[names.resource(self.name, what)] = layer
        return {**layers, METRICS: _truth_metrics(estimate)}


def _truth_metrics(estimate):
    """Ray counts and the truth's own uncertainty (rays_per_s is added from the pass's timing)."""
    if not estimate.samples.size:
        return {"rays": 0}
    return {
        "rays": estimate.rays,
        "samples_mean": float(estimate.samples.mean()),
        "samples_max": int(estimate.samples.max()),
        "stderr_max": float(estimate.stderr.max()),
        "stderr_rms": float(np.sqrt(np.mean(estimate.stderr**2))),
    }
