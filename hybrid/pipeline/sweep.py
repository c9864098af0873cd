"""Parameter sweeps: the error each setting buys and what it costs, on one scene in one run.

A sweep grid names technique options and their values
(``shadow_map.size=256,512,1024``); every technique is swept over the
product of its own options. Scene parameters (``light.disk.radius=0.5,1,2``,
:mod:`hybrid.scene.variants`) multiply the grid: every technique
configuration runs in every scene variant, each variant with its own truth. Each configuration runs the analysis with the
same frame and reuse cache, so the G-buffer and the ray-traced truth are
computed once. Each configuration's record is written atomically to
``<out>/sweep/<technique>/<hash>.json`` as soon as it finishes, so a sweep
killed part-way and started again skips what it has and computes the rest.
With ``workers`` or ``scheduler`` the configurations run on a Dask cluster,
each worker with its own EGL context and truth cache; results merge into the
same store. Without ``--metric`` a sweep charts :data:`DEFAULT_METRICS` of
the effects its techniques serve (:func:`default_metrics`).
"""

import hashlib
import itertools
import json
import math
import shutil
import tomllib
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

from .. import __version__
from ..core import names
from ..core.errors import HybridError, unreadable
from ..report.atomic import atomic_write_text, remove_temps
from ..core.results import AMBIENT_OCCLUSION, EFFECTS, HARD_SHADOWS, HEADLINE_METRICS, SOFT_SHADOWS, TRANSLUCENT_SHADOWS


#: The grid's entry for scene parameters (a technique cannot be called this: it is not an identifier).
SCENE = "light."

#: The prefix of the folder a sweep's fronts and charts are staged in (a hidden one in the report folder).
FRONTS_STAGED = ".fronts.new-"

#: The most configurations one sweep runs. Each is at least a render and a comparison (0.1 to 1 s on
#: a small scene, more with large maps or a sampled truth), so past this a sweep runs for hours:
#: it is refused before anything runs, to be split or thinned.
MAX_CONFIGURATIONS = 1000

#: The memory one local sweep worker holds: a process of its own with hybrid, its EGL context, Embree's
#: scene and a configuration's buffers (measured: 0.36 GiB at its peak on sphere-over-plane at 64x48).
WORKER_MEMORY = 2**29

#: What a sweep charts without ``--metric``, per effect (the kind of a technique's results): each effect's headline, then mae.
DEFAULT_METRICS = {
    HARD_SHADOWS: (HEADLINE_METRICS[HARD_SHADOWS], "edge_aliasing", "mae"),  # mae equals misclassified here, so it shares that chart
    SOFT_SHADOWS: (HEADLINE_METRICS[SOFT_SHADOWS], "mae"),
    AMBIENT_OCCLUSION: (HEADLINE_METRICS[AMBIENT_OCCLUSION], "mae"),
    TRANSLUCENT_SHADOWS: (HEADLINE_METRICS[TRANSLUCENT_SHADOWS],),
}


def default_metrics(records):
    """The :data:`DEFAULT_METRICS` of the effects of the records' techniques, in :data:`EFFECTS` order, each once."""
    from ..techniques import TECHNIQUES, load_all

    load_all()
    effects = {getattr(TECHNIQUES.get(record["technique"]), "effect", None) for record in records}  # a record of an uninstalled technique has none
    return list(dict.fromkeys(metric for effect in EFFECTS if effect in effects for metric in DEFAULT_METRICS[effect]))


@dataclass(frozen=True)
class Configuration:
    technique: str
    options: tuple  # sorted (option, value) pairs
    scene: tuple = ()  # sorted (light.<name>.<key>, value) pairs: the scene variant

    @property
    def key(self):
        fields = [self.technique, list(self.options)] + ([list(self.scene)] if self.scene else [])  # a plain scene keeps its old keys
        text = json.dumps(fields, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def describe(self):
        from ..scene.variants import describe

        variant = f" in {describe(self.scene)}" if self.scene else ""
        return f"{self.technique}(" + ", ".join(f"{k}={v}" for k, v in self.options) + ")" + variant


def parse_params(params):
    """``["shadow_map.size=256,512"]`` -> {"shadow_map": {"size": [256, 512]}}, values typed by the option.

    Scene parameters go under :data:`SCENE`: ``["light.disk.radius=0.5,1"]``
    -> {SCENE: {"light.disk.radius": [0.5, 1.0]}}.
    """
    from ..scene.variants import is_scene_parameter, parse_scene_setting
    from ..techniques import parse_setting

    grid = {}
    for text in params:
        target, _, values = text.partition("=")
        for raw in values.split(","):
            if is_scene_parameter(target):
                name, value = parse_scene_setting(f"{target}={raw}")
                grid.setdefault(SCENE, {}).setdefault(name, []).append(value)
                continue
            technique, option, value = parse_setting(f"{target}={raw}")
            grid.setdefault(technique, {}).setdefault(option, []).append(value)
    return grid


def with_default_techniques(grid, scene):
    """A grid of scene parameters alone sweeps the scene's default techniques, each at its own options, in every variant."""
    if set(grid) != {SCENE}:
        return grid
    from .analysis import select_techniques

    return {**grid, **{name: {} for name in select_techniques(scene)}}


def load_sweep_file(path):
    """A TOML sweep file: ``[param]`` with ``"technique.option" = [values]``; optional ``scene``, ``resolution``, ``[truth]``."""
    path = Path(path)
    if not path.is_file():
        raise HybridError(f"{path}: no such sweep file" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise HybridError(f"{path}: not valid TOML: {err}") from None
    except UnicodeDecodeError:
        raise HybridError(f"{path}: not UTF-8 text (TOML files are UTF-8)") from None
    except OSError as err:
        raise HybridError(unreadable(path, err)) from None
    unknown = set(data) - {"param", "scene", "resolution", "truth"}
    if unknown:
        raise HybridError(f"{path}: unknown key '{sorted(unknown)[0]}' (known: param, scene, resolution, truth)")
    _check_types(path, data)
    params = [f"{key}={','.join(str(v) for v in values)}" for key, values in data.get("param", {}).items()]
    return data, params


def _check_types(path, data):
    """Each key of a sweep file of its own type, named in one line where it is not."""
    if not isinstance(data.get("param", {}), dict):
        raise HybridError(f"{path}: param: must be a table of \"technique.option\" = [values]")
    for key, values in data.get("param", {}).items():
        if not isinstance(values, list) or not values or not all(isinstance(v, (int, float, str, bool)) for v in values):
            raise HybridError(f"{path}: param.\"{key}\": must be a non-empty list of values, e.g. [256, 512]")
    if not isinstance(data.get("truth", {}), dict):
        raise HybridError(f"{path}: truth: must be a table, e.g. [truth] tolerance = 0.02")
    if "scene" in data and not isinstance(data["scene"], str):
        raise HybridError(f"{path}: scene: must be a built-in scene's name or a scene file")
    resolution = data.get("resolution", [1, 1])
    if not (isinstance(resolution, list) and len(resolution) == 2 and all(isinstance(v, int) and v > 0 for v in resolution)):
        raise HybridError(f"{path}: resolution: must be [width, height], two positive integers")


def check_workers(workers, available=None):
    """Refuse, before any starts, more local workers than the machine's memory holds, naming what they would need."""
    from ..scene.preflight import available_memory

    have = available_memory() if available is None else available
    if workers * WORKER_MEMORY > have:
        raise HybridError(f"workers {workers}: {workers} worker processes need about {workers * WORKER_MEMORY / 2**30:.1f} GiB of memory "
                          f"({WORKER_MEMORY / 2**30:.1f} GiB each) but {have / 2**30:.1f} GiB is available; run fewer", fields=("workers",))  # fmt: skip


def configurations(grid):
    """Every configuration of the grid: per technique, the product of its options' values, in every scene variant.

    A grid of more than :data:`MAX_CONFIGURATIONS` is refused, counted before any is made.
    """
    count = math.prod(len(values) for values in grid.get(SCENE, {}).values()) * sum(
        math.prod(len(values) for values in settings.values()) for technique, settings in grid.items() if technique != SCENE
    )
    if count > MAX_CONFIGURATIONS:
        raise HybridError(f"params: {count} configurations; a sweep runs at most {MAX_CONFIGURATIONS} (sweep fewer values, or split it)", fields=("params",))
    variants = list(_product(grid.get(SCENE, {}))) or [()]
    return [Configuration(technique, options, variant) for variant in variants for technique, settings in grid.items() if technique != SCENE for options in _product(settings)]


def _product(settings):
    """Every combination of the values of ``settings`` {name: [values]}: tuples of sorted (name, value) pairs; no settings, one: ()."""
    names = sorted(settings)
    return [tuple(zip(names, values)) for values in itertools.product(*(settings[n] for n in names))]


class SweepStore:
    """The per-configuration records of a sweep under ``<out>/sweep/``."""

    def __init__(self, out_dir, identity):
        self.root = Path(out_dir) / "sweep"
        self.identity = identity  # scene, resolution, seed: a record of another run is not reused

    def path(self, configuration):
        return self.root / configuration.technique / f"{configuration.key}.json"

    @contextmanager
    def hold(self):
        """Hold the store and its folder for one sweep: a second sweep into it is refused; a killed run's temp files are removed.

        The lock is an advisory ``flock`` on ``sweep/.lock``
        (:func:`~hybrid.report.report_set.exclusive`): released by the kernel
        when the process ends however it ends, so a killed sweep never leaves
        the store locked, and removed when the sweep ends with the folders it
        made where they are still empty. The temp files go
        from the records' folders, and the staged fronts, charts and
        index.html from the folder they are written into (``sweep/``'s
        parent): a sweep writes those while it holds the store.
        """
        from ..report.report_set import exclusive, made

        busy = HybridError(f"{self.root}: another hybrid sweep is writing here; wait for it or sweep into another folder", fields=("out",))
        with made(self.root), exclusive(self.root / ".lock", busy):
            for folder in (self.root.parent, *filter(Path.is_dir, self.root.iterdir())):
                remove_temps(folder)
            for staged in self.root.parent.glob(FRONTS_STAGED + "*"):
                shutil.rmtree(staged, ignore_errors=True)
            try:
                yield self
            finally:  # a sweep whose first record found the disk full leaves no folder it made
                for folder in filter(Path.is_dir, self.root.iterdir()):
                    if not any(folder.iterdir()):
                        folder.rmdir()

    def done(self, configuration):
        return self._read(self.path(configuration)) is not None

    def _read(self, path):
        """The records stored at ``path`` for this sweep's identity; None where it holds none (missing, of another run, foreign or damaged)."""
        try:
            document = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            return None  # a folder, binary or cut-off file: not a record (atomic writes never leave half of one)
        if not isinstance(document, dict) or document.get("identity") != self.identity:
            return None
        records = document.get("records")
        return records if isinstance(records, list) and all(isinstance(record, dict) for record in records) else None

    def save(self, configuration, records):
        document = {"identity": self.identity, "configuration": configuration.describe(), "records": records}
        atomic_write_text(self.path(configuration), json.dumps(document, indent=2, sort_keys=True) + "\n")

    def records(self):
        """Every stored record of this sweep's identity."""
        out = []
        for path in sorted(self.root.glob("*/[!.]*.json")):  # not a temp file of an unfinished write
            out += self._read(path) or []  # a damaged record was computed again; a foreign file is not this sweep's
        return out


def sweep_identity(loaded, source, size, settings):
    """What a stored sweep record must match to be reused: scene, resolution, analysis settings and hybrid's version."""
    identity = {"scene": loaded.name, "source": source, "resolution": list(size), "seed": settings.seed, "hybrid": __version__}
    if settings.ao_truth != type(settings.ao_truth)():  # records of the default truth keep their identity
        identity["truth"] = asdict(settings.ao_truth)
    if Path(source).is_file():  # an edited scene file is another scene
        identity["scene_sha256"] = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return identity


_WORKER_STATE = {}  # per process: (scene source, resolution, settings, variant) -> (scene, frame, reuse cache)


def run_configuration(source, resolution, settings, repeats, configuration):
    """Analyse one configuration with analysis ``settings``; the records of its results. Runs in the caller or on a Dask worker."""
    from .analysis import analyze

    scene, frame, reuse = _worker_state(source, resolution, settings, configuration.scene)
    scene, techniques = techniques_of(scene, configuration)
    analysis = analyze(scene, techniques, settings=settings, repeats=repeats, frame=frame, reuse=reuse)
    results = analysis.document["results"]
    renderer = analysis.document["versions"]["gl_renderer"]
    return [
        {"result": key, "technique": configuration.technique, "options": result["options"], "scene": dict(configuration.scene),
         "metrics": result["metrics"], "time_ms": result["time_ms"], "renderer": renderer}  # fmt: skip
        for key, result in results.items()
        if names.parse(key).subject == configuration.technique
    ]


def techniques_of(scene, configuration):
    """(``scene`` running only the configuration's technique, {its name: its instance}): the options checked as the technique checks them."""
    from dataclasses import replace

    from .analysis import select_techniques

    scene = replace(scene, techniques=(configuration.technique,))
    return scene, select_techniques(scene, {configuration.technique: dict(configuration.options)})


def _worker_state(source, resolution, settings, variant=()):
    key = (source, tuple(resolution) if resolution else None, settings, variant)
    if key not in _WORKER_STATE:
        from ..scene.source import load_scene
        from ..scene.variants import apply_scene_settings
        from .frame import Frame

        scene = apply_scene_settings(load_scene(source, resolution), variant)
        _WORKER_STATE[key] = (scene, Frame(scene, seed=settings.seed), {})
    return _WORKER_STATE[key]


def run_sweep(store, pending, run, *, client=None, on_done=None):
    """Run ``pending`` configurations with ``run(configuration)``, storing each record as it arrives."""
    if client is None:
        for configuration in pending:
            store.save(configuration, run(configuration))
            if on_done:
                on_done(configuration)
        return
    from distributed import as_completed

    futures = {client.submit(run, configuration, pure=False): configuration for configuration in pending}
    for future in as_completed(futures):
        configuration = futures[future]
        store.save(configuration, future.result())
        if on_done:
            on_done(configuration)
