"""hybrid's Python API: load a scene, analyse it, compare your own buffers, sweep options, hold a baseline.

Every analysis (:func:`analyze`, :func:`compare_buffers`) goes through
:func:`_run`: the memory and GL checks made before any work, the analysis
(:func:`hybrid.pipeline.analysis.analyze`), and, where a folder is given,
the report written as one set that replaces the folder's previous report
whole (:mod:`hybrid.report.report_set`); :func:`sweep` and :func:`regress`
run the same analysis per configuration or check
(:mod:`hybrid.pipeline.sweep`, :mod:`hybrid.pipeline.regress`). The CLI's commands
are shells over these functions and :mod:`hybrid.testing` calls
:func:`analyze`; the settings of every run, the CLI's, a regression check's
and a test's included, come from one builder
(:meth:`hybrid.pipeline.analysis.Settings.for_scene`), so a scene's
``[truth]`` table is honoured however a run starts.

A run returns a :class:`Report`: each result's metrics with their 95%
intervals, its layers as numpy arrays, the truths, the timings, the ranked
summary, and :meth:`Report.write` for the EXR/HTML report. docs/api.md
shows each function with an example.
"""

import re
from collections.abc import Mapping
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from .compare.error_classes import DEFAULT_EDGE_WIDTH
from .core import names
from .core.errors import HybridError
from .pipeline.analysis import Settings
from .report.out_folder import writable_folder, writing
from .scene.model import Scene

EXTERNAL_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")  # an external renderer's name is a result key's subject


def load_scene(source, resolution=None):
    """The :class:`~hybrid.scene.model.Scene` ``source`` gives, at ``resolution`` ((W, H) or "WxH"; default the scene's).

    ``source`` is a built-in scene's name, a scene file (.toml, .gltf, .glb),
    a dict in the scene file's layout, or a ``Scene`` built in code.
    """
    from .scene.preflight import check_scene
    from .scene.scene_file import scene_from_dict
    from .scene.source import checked_resolution, load_scene as load_source, parse_resolution

    if isinstance(source, Scene):
        scene = source.camera_relative()  # as every loaded scene is: float32 keeps its precision near the eye
        check_scene(scene)
    elif isinstance(source, Mapping):
        named = str(source.get("name", "scene"))
        scene = scene_from_dict(dict(source), source=named)
        check_scene(scene, source=named)
    else:
        scene = load_source(str(source))  # checks it
    _check_truth(scene, source)
    if resolution is None:
        return scene
    return scene.with_resolution(*(parse_resolution(resolution) if isinstance(resolution, str) else checked_resolution(*resolution)))


def _check_truth(scene, source):
    """A scene file's ``[truth]`` table, its limits checked where they are kept (TruthSampling), so that a refusal names the file."""
    if scene.truth:  # else nothing to check, and the truth's module (numba's) need not load
        from .truth.ambient_occlusion import TruthSampling

        try:
            TruthSampling.from_values(scene.truth)
        except ValueError as err:
            named = source.get("name", "scene") if isinstance(source, Mapping) else getattr(source, "name", source)
            raise HybridError(f"{named}: [truth] {err}") from None


def analyze(scene, techniques=None, *, options=None, shadow_map_size=None, resolution=None, edge_width=DEFAULT_EDGE_WIDTH,
            truth=None, seed=0, repeats=3, on_step=None, out=None, source=None, previews=True):  # fmt: skip
    """Render ``techniques`` on ``scene``, trace the truths, compare; the :class:`Report`.

    ``scene``: what :func:`load_scene` takes. ``techniques``: names (or a
    user's .glsl file, or ``"truth"`` for the truths alone) [default: the
    scene's, else every technique of its effects]. ``options``:
    ``{technique: {option: value}}`` over the scene file's; an option for a
    technique that does not run is an error. ``shadow_map_size`` sets
    ``size`` of every shadow-map technique. ``truth``: the AO truth's
    sampling over the scene's ``[truth]`` (``{option: value}``). ``repeats``:
    timed repeats after a warm-up run. ``on_step(index, total, pass_)`` is
    called before each pass. With ``out`` the report is written there too
    (``previews=False``: without its PNG previews, see :meth:`Report.write`).
    """
    source = _source(scene, source)
    scene = load_scene(scene, resolution)
    scene, producers = select_producers(scene, techniques, options, shadow_map_size)
    settings = Settings.for_scene(scene, edge_width=edge_width, seed=seed, truth=truth)
    return _run(scene, producers, settings, source=source, repeats=repeats, on_step=on_step, out=out, previews=previews)


def compare_buffers(scene, *, visibility=None, ao=None, ao_definition="uniform,none", texels=None, shadow_maps=None, name="external",
                    techniques=(), options=None, resolution=None, skip_registration_check=False, truth=None, seed=0, on_step=None,
                    out=None, source=None):  # fmt: skip
    """Measure buffers rendered outside hybrid against the truth, like a built-in technique; the :class:`Report`.

    ``visibility``: ``{light: buffer}``, 1 lit, 0 shadowed; ``ao``: a buffer,
    1 open, 0 occluded, estimating ``ao_definition``
    (``WEIGHTING[,FALLOFF[,RADIUS]]``). A buffer is an (H, W) array or a file
    (``FILE[:CHANNEL]``, .exr, .png or .npy) of the scene's size, row 0 at
    the top. ``texels`` (``{light: (H, W, 2) array or file}``) and
    ``shadow_maps`` (``{light: FILE.json}``, as ``hybrid export`` writes)
    give the sampling-error metric d. ``techniques`` are built-in ones to
    measure beside. A buffer outside [0, 1], constant where the truth is
    not, or that matches the truth far better inverted, mirrored or shifted
    is refused in one line (:mod:`hybrid.external.buffers`) unless
    ``skip_registration_check``.
    """
    from .external.producer import ExternalProducer

    if not visibility and ao is None:
        raise HybridError("compare: give at least one visibility buffer (of a light) or an AO buffer", fields=("visibility", "ao"))
    if not EXTERNAL_NAME.fullmatch(name):
        raise HybridError(f"name {name!r}: use letters, digits, '_' and '-'", fields=("name",))
    source = _source(scene, source)
    scene = load_scene(scene, resolution)
    shape = (scene.camera.height, scene.camera.width)
    fractions = not skip_registration_check  # values outside [0, 1] are refused before any metric, unless the check is skipped
    buffers = {light: _buffer(values, shape, f"visibility {light}", fractions) for light, values in _per_light(visibility, "visibility", scene).items()}
    ao_buffer = (*_buffer(ao, shape, "ao", fractions), _definition(ao_definition, scene.ao_radius)) if ao is not None else None
    # Shadows and AO are two producers (<name> and <name>_ao): each kind's preview is its producer's one image.
    external = [ExternalProducer(name, buffers, None, _texels(texels, shadow_maps, buffers, scene))] if buffers else []
    external += [ExternalProducer(f"{name}_ao" if buffers else name, None, ao_buffer)] if ao_buffer else []
    scene, producers = select_producers(scene, techniques or [], options, None)
    for producer in external:
        if producer.name in producers:
            raise HybridError(f"name {producer.name}: a built-in technique has that name; choose another", fields=("name",))
        producers[producer.name] = producer
    settings = Settings.for_scene(scene, seed=seed, truth=truth)
    check = None if skip_registration_check else (lambda report: [_check_registration(producer, report.layers) for producer in external])
    return _run(replace(scene, techniques=tuple(producers)), producers, settings, source=source, repeats=0, on_step=on_step, out=out, check=check)


def sweep(scene, params, *, out=None, resolution=None, metrics=None, truth=None, seed=0, repeats=3, workers=0, scheduler=None,
          on_progress=None, on_note=None, charts=True):  # fmt: skip
    """Sweep technique options (and scene parameters) on ``scene``: each configuration's error and cost, Pareto fronts; the :class:`Sweep`.

    ``scene``: a built-in scene's name or a scene file (each worker loads it
    itself). ``params``: ``["shadow_map.size=256,512,1024",
    "light.disk.radius=0.5,1"]``; each technique is swept over the product of
    its options, in every scene variant. Records are stored under
    ``out/sweep/`` (default ``reports/SCENE``) as they finish, so a sweep run
    again skips what it has; pareto.csv, pareto.json and a chart per metric
    (``metrics``, default the swept effects' own) go to ``out``. ``workers`` (a local Dask cluster) or
    ``scheduler`` (an address) run configurations in parallel.
    ``charts=False`` draws no chart (pareto.csv and pareto.json still; an
    earlier sweep's charts in ``out`` are removed, as they would contradict
    them), for a script that reads the fronts.
    ``on_progress(done, total, configuration)`` follows the run;
    ``on_note(text)`` hears what is said on the way.
    """
    from functools import partial

    from .pipeline.sweep import SweepStore, check_workers, configurations, parse_params, run_configuration, run_sweep, sweep_identity, with_default_techniques

    note = on_note or (lambda text: None)
    if isinstance(scene, (Scene, Mapping)):
        raise HybridError("sweep: give a built-in scene's name or a scene file (each configuration loads the scene itself)", fields=("scene",))
    if not params:
        raise HybridError("sweep: give at least one parameter, TECHNIQUE.OPTION=V1,V2", fields=("params",))
    try:
        grid = parse_params(params)
    except ValueError as err:
        raise HybridError(f"params {err}", fields=("params",)) from None
    source = str(scene)
    loaded = load_scene(source, resolution)
    grid = with_default_techniques(grid, loaded)
    folder = writable_folder(out if out is not None else Path("reports") / loaded.name)
    size = [loaded.camera.width, loaded.camera.height]
    settings = Settings.for_scene(loaded, seed=seed, truth=truth)
    store = SweepStore(folder, sweep_identity(loaded, source, size, settings))
    todo = configurations(grid)
    _check_configurations(loaded, todo, source=source)
    _check_metrics(metrics)
    check_workers(workers)
    # The store is held until the charts are written: what a killed run left beside them, the next one removes (SweepStore.hold).
    with _dask_client(workers, scheduler) as client, store.hold():  # a scheduler that cannot be reached leaves no store behind
        pending = [c for c in todo if not store.done(c)]
        note(f"sweep of {loaded.name}: {len(todo)} configurations, {len(todo) - len(pending)} already stored")
        done = iter(range(1, len(pending) + 1))
        progress = (lambda configuration: on_progress(next(done), len(pending), configuration)) if on_progress else None
        with writing(folder, "the sweep's records (a rerun keeps those stored)"):
            run_sweep(store, pending, partial(run_configuration, source, tuple(size), settings, repeats), client=client, on_done=progress)
        records = store.records()
        charted = charted_metrics(records, metrics, note)
        return Sweep(folder, records, charted, _write_fronts(folder, records, charted, f"({loaded.name}, {size[0]}x{size[1]})", charts=charts))


def _write_fronts(folder, records, charted, title, *, charts=True):
    """pareto.csv, pareto.json, a chart per charted metric (with ``charts``) and index.html again into ``folder``, as one set; the charts' stems.

    Each is written into a folder staged beside them and they are renamed
    in once all are written, so a disk that fills on the way leaves the
    previous set whole (a rename takes no space; SweepStore.hold removes
    what a killed run staged).
    """
    import shutil
    import tempfile

    from .pipeline.sweep import FRONTS_STAGED
    from .report.pareto import coinciding, plot_fronts, remove_other_charts, write_front_files

    renderer = next((r["renderer"] for r in records if r.get("renderer")), "unknown renderer")
    with writing(folder, "the sweep's fronts and charts"):
        staged = Path(tempfile.mkdtemp(prefix=FRONTS_STAGED, dir=folder))
        try:
            write_front_files(staged, records, charted)
            drawn = [plot_fronts(staged, records, m, renderer=renderer, title=title, same=same) for m, same in coinciding(records, charted).items()] if charts else []
            remove_other_charts(folder, drawn)
            _refresh_html(folder, staged)
            for path in staged.iterdir():
                path.replace(folder / path.name)
        finally:
            shutil.rmtree(staged, ignore_errors=True)
    return drawn


@dataclass(frozen=True)
class Sweep:
    """A sweep's records and what was charted of them.

    ``records``: one dict per result of each configuration (``result``,
    ``technique``, ``options``, ``scene`` variant, ``metrics``, ``time_ms``,
    ``renderer``); ``metrics``: the error metrics charted; ``charts``: the
    chart stems written to ``folder`` (``pareto_misclassified``: .png, .svg).
    """

    folder: Path
    records: list
    metrics: list
    charts: list

    def fronts(self, metric):
        """{result key [scene variant]: (its records, those on the Pareto front of ``metric`` against time)}."""
        from .report.pareto import fronts

        return fronts(self.records, metric)


def regress(baseline, *, on_check=None):
    """Run every check of a baseline TOML file (:mod:`hybrid.pipeline.regress`); the :class:`Regression`.

    ``on_check(label)`` is called before each check. A metric against a
    sampled truth is judged against the truth's noise, corrected for the
    number of such tests.
    """
    from .pipeline.regress import evaluate, load_baseline, run_checks

    baseline = Path(baseline)
    document = load_baseline(baseline)
    runs = run_checks(document, baseline.parent, on_check=on_check, baseline=baseline)
    return Regression(baseline, document, runs, evaluate(runs))


@dataclass(frozen=True)
class Regression:
    """The checks of one baseline: each check's run, every bound's outcome, and the reports of those that failed.

    ``runs``: one :class:`~hybrid.pipeline.regress.CheckRun` per check
    (``label``, result ``key``, ``metrics``); ``outcomes``: one
    :class:`~hybrid.pipeline.regress.Outcome` per bound (``check``,
    ``metric``, ``value``, ``bound``, ``held``, ``note``).
    """

    baseline: Path
    document: object = field(repr=False)
    runs: list
    outcomes: list

    @property
    def held(self):
        return all(outcome.held for outcome in self.outcomes)

    @property
    def failed(self):
        """The labels of the checks with a bound that did not hold."""
        return sorted({outcome.check for outcome in self.outcomes if not outcome.held})

    def report(self, label):
        """The :class:`Report` of the check ``label``."""
        run = next(run for run in self.runs if run.label == label)
        return Report(run.analysis, source=str(self.baseline), options={})

    def write_reports(self, folder):
        """Write each failed check's report into its own folder under ``folder``; those folders."""
        written = []
        for label in self.failed:
            written.append(Path(folder) / label.replace(":", "-").replace("/", "-"))
            self.report(label).write(written[-1])
        return written

    def updated(self):
        """The baseline's text with every stored ``value`` set to the value measured now (the file is not written)."""
        from .pipeline.regress import update

        return update(self.document, self.runs).as_string()


@dataclass(frozen=True)
class Result:
    """One result of a report (``shadow_map:sun``, ``ssao``, ``truth:sun``): its metrics, options, time and layers.

    ``role`` is ``technique``, ``truth`` or ``scene``; ``effect`` the effect
    it serves. ``metrics`` is metrics.json's entry: a metric against a
    sampled truth has its 95% interval beside it (:meth:`interval`).
    ``time_ms`` holds wall, cpu and gpu times (ms) and their spread.
    ``layers`` maps each layer's last name part (``visibility``,
    ``error_class``, ``d``) to its float32 array, (H, W) or (H, W, C).
    """

    key: str
    role: str
    effect: str | None
    metrics: dict
    options: dict
    time_ms: dict
    layers: dict

    def interval(self, metric):
        """The 95% interval (low, high) of ``metric``; None where its truth is exact (no noise to bound)."""
        if metric not in self.metrics:
            raise KeyError(f"{self.key} has no metric '{metric}' (metrics: {', '.join(sorted(self.metrics))})")
        interval = self.metrics.get(f"{metric}_interval")
        return None if interval is None else tuple(interval)

    def layer(self, what):
        """The layer ``what`` of this result as a numpy array (``result.layer("error_class")``)."""
        if what not in self.layers:
            raise KeyError(f"{self.key} has no layer '{what}' (layers: {', '.join(sorted(self.layers))})")
        return self.layers[what]


class Report:
    """One analysis: its results, truths, layers and timings, and the report it writes.

    ``results``: ``{key: Result}`` of the techniques (and external
    renderers); ``truths``: ``{key: Result}`` of the truths they were
    measured against; ``layers``: every layer ``{name: array}``;
    ``document``: metrics.json as a dict; ``summary``: one ranked table per
    effect (:func:`hybrid.report.ranking.rank`); ``costs``: what was spent
    outside the techniques; ``files``: what the last :meth:`write` wrote.
    """

    def __init__(self, analysis, *, source, options):
        self.source, self.options, self.files = source, options, []
        self._analysis = analysis
        grouped = {}
        for layer, values in analysis.layers.items():
            name = names.parse(layer)
            grouped.setdefault(name.key, {})[name.what] = values
        every = {key: _result(key, entry, grouped.get(key, {})) for key, entry in analysis.document["results"].items()}
        self.results = {key: result for key, result in every.items() if result.role == "technique"}
        self.truths = {key: result for key, result in every.items() if result.role == "truth"}

    @property
    def document(self):
        return self._analysis.document

    @property
    def layers(self):
        return self._analysis.layers

    @property
    def summary(self):
        from .report.ranking import rank

        return rank(self.document)

    @property
    def costs(self):
        from .report.ranking import costs

        return costs(self.document)

    def write(self, folder, *, previews=True):
        """Write report.exr, metrics.json, the previews and index.html into ``folder``, replacing its report whole; the files.

        ``previews=False`` writes no PNG preview (a script that reads
        metrics.json or the EXR need not wait for them): index.html then
        shows the tables alone.
        """
        from .report.report_set import hold

        folder = writable_folder(folder)
        with hold(folder):
            return self._publish(folder, previews=previews)

    def _publish(self, folder, *, previews=True):
        """Write into ``folder``, which the caller holds (:func:`hybrid.report.report_set.hold`)."""
        from .report.report_set import publish
        from .report.write import write_report

        with writing(folder, "the report"):
            self.files = publish(folder, lambda staged: write_report(self._analysis, staged, source=self.source, options=self.options, previews=previews))
        return self.files

    def __repr__(self):
        width, height = self.document["resolution"]
        return f"<Report {self.document['scene']} {width}x{height}: {', '.join(self.results) or 'truths only'}>"


def _run(scene, producers, settings, *, source, repeats, on_step, out, check=None, previews=True):
    """Check limits, analyse ``scene`` with ``producers``, ``check(report)`` if given, write to ``out`` if given.

    The folder is held for the whole run, so a second run into it is refused
    before it starts; the report is written only when the analysis and the
    check succeeded.
    """
    from .pipeline.analysis import analyze as run_analysis
    from .raster.gl import check_gl_limits, create_context
    from .report.report_set import hold
    from .scene.preflight import preflight

    map_sizes = _map_sizes(producers)
    preflight(scene, map_sizes, source=source)
    folder = writable_folder(out) if out is not None else None
    check_gl_limits(scene, map_sizes, create_context())
    options = {"edge_width": settings.edge_width, "seed": settings.seed, "repeats": repeats, "truth": asdict(settings.ao_truth),
               **{name: producer.options_dict() for name, producer in producers.items()}}  # fmt: skip
    with hold(folder) if folder is not None else nullcontext():
        analysis = run_analysis(scene, producers, settings=settings, repeats=repeats, on_step=on_step)
        report = Report(analysis, source=source, options=options)
        if check is not None:
            check(report)
        if folder is not None:
            report._publish(folder, previews=previews)
    return report


def _result(key, entry, layers):
    return Result(key, entry.get("role", "technique"), entry.get("effect"), entry["metrics"], entry["options"], entry["time_ms"], layers)


def _source(scene, source):
    """What the report names as the scene's source: ``source``, else the name or file ``scene`` was given as."""
    if source is not None:
        return str(source)
    if isinstance(scene, Scene):
        return scene.name
    return str(scene.get("name", "scene")) if isinstance(scene, Mapping) else str(scene)


def select_producers(scene, techniques=None, options=None, shadow_map_size=None):
    """(the scene to analyse, its technique instances): ``techniques`` [default the scene's] with ``options`` over the scene's.

    What :func:`analyze` runs, as its arguments say; ``hybrid plan`` shows it.
    """
    from .pipeline.analysis import select_techniques
    from .techniques import TECHNIQUES, load_all, resolve

    chosen = None if techniques is None else [str(techniques)] if isinstance(techniques, (str, Path)) else [str(t) for t in techniques]
    if chosen is not None:
        scene = replace(scene, techniques=tuple(resolve(chosen)))
    given = {name: dict(values) for name, values in (options or {}).items()}
    overrides = dict(given)
    if shadow_map_size is not None:
        load_all()
        for name, cls in TECHNIQUES.items():
            if "size" in cls.option_names():
                overrides[name] = {"size": shadow_map_size, **overrides.get(name, {})}
    producers = select_techniques(scene, overrides) if chosen != [] else {}  # none asked for: none (compare's default)
    idle = [name for name in given if name not in producers]
    if idle:
        raise HybridError(f"options {idle[0]}: technique '{idle[0]}' is not run here (run it too, or drop its options)", fields=("options",))
    return scene, producers


def _buffer(values, shape, what, fractions):
    """(spec, (H, W) float64) of a buffer given as an array or a file spec; ``what`` names an array in messages; ``fractions``: refuse values outside [0, 1]."""
    from .external.buffers import checked_buffer, read_buffer

    if isinstance(values, (str, Path)):
        return str(values), read_buffer(str(values), shape, fractions=fractions)
    return f"{what} (an array)", checked_buffer(values, shape, f"{what} (an array)", fractions=fractions)


def _per_light(buffers, what, scene):
    """``buffers`` {light: ...}, each light checked against the scene's."""
    lights = [light.name for light in scene.lights]
    for light in buffers or {}:
        if light not in lights:
            raise HybridError(f"{what} {light}: the scene has no light '{light}' (lights: {', '.join(lights)})", fields=(what,))
    return dict(buffers or {})


def _texels(texels, shadow_maps, visibility, scene):
    """{light: (spec, (H, W, 2) texel coordinates, frustum)}: a user's map for d, with its visibility and frustum."""
    from .external.buffers import checked_texels, read_shadow_map, read_texels

    shape = (scene.camera.height, scene.camera.width)
    maps = _per_light(shadow_maps, "shadow_maps", scene)
    out = {}
    for light, values in _per_light(texels, "texels", scene).items():
        if light not in maps or light not in visibility:
            raise HybridError(f"texels {light}: give the shadow map of {light} and its visibility too", fields=("texels", "shadow_maps", "visibility"))
        if isinstance(values, (str, Path)):
            spec, coordinates = str(values), read_texels(str(values), shape)
        else:
            spec = f"texels {light} (an array)"
            coordinates = checked_texels(values, shape, spec)
        out[light] = (spec, coordinates, read_shadow_map(str(maps[light]), scene.origin))
    return out


def _definition(text, radius):
    """``text`` as a :class:`~hybrid.core.results.Definition`, its radius the scene's (``radius``) where it names none."""
    from .core.results import Definition

    if isinstance(text, Definition):
        return text
    try:
        return Definition.parse(text, radius)
    except ValueError as err:
        raise HybridError(f"ao_definition {err}", fields=("ao_definition",)) from None


def _check_registration(producer, layers):
    """Each buffer against its truth over the compared pixels: flipped or shifted ones are refused."""
    from .compare.error_classes import NOT_RECEIVER
    from .external.buffers import check_registration

    for light, (spec, values) in producer.visibility.items():
        compared = layers[names.resource(producer.name, "error_class", light)] != NOT_RECEIVER
        check_registration(spec, values, layers[names.truth_visibility(light)], compared, lit_at=0.5)
    if producer.ao is not None:
        spec, values, definition = producer.ao
        compared = (layers[names.COVERAGE] > 0.5) & (layers[names.PRIMARY_AGREEMENT] > 0.5)
        check_registration(spec, values, layers[names.resource(definition.truth, "ao")], compared)


def _check_configurations(loaded, todo, *, source):
    """Build every configuration and hold its maps to the memory and GL limits: a value they refuse is found before the first one runs, with nothing stored."""
    from .pipeline.sweep import techniques_of
    from .raster.gl import check_gl_limits, create_context
    from .scene.preflight import check_camera_outside, check_memory
    from .scene.variants import apply_scene_settings

    variants = {variant: apply_scene_settings(loaded, variant) for variant in dict.fromkeys(c.scene for c in todo)}  # a light the scene lacks, too
    check_camera_outside(loaded, source=source)
    context = create_context()
    for configuration in todo:
        try:
            scene, producers = techniques_of(variants[configuration.scene], configuration)
            map_sizes = _map_sizes(producers)
            check_memory(scene, map_sizes, source=source)
            check_gl_limits(scene, map_sizes, context)
        except HybridError as err:
            raise HybridError(f"params {configuration.describe()}: {err}", fields=("params",)) from None


def _check_metrics(asked):
    """Refuse a metric to chart that the catalogue does not know, before the sweep runs (one it knows but no configuration measures is found after)."""
    from difflib import get_close_matches

    from .core.metrics import CATALOGUE, find
    from .techniques import load_all

    load_all()  # a packaged technique declares its metrics as it is imported
    unknown = [metric for metric in asked or () if find(metric) is None]
    if unknown:
        close = get_close_matches(unknown[0], CATALOGUE, n=3)
        raise HybridError(f"metrics {unknown[0]}: no metric of that name" + (f" (did you mean {', '.join(close)}?)" if close else ""), fields=("metrics",))


def _map_sizes(producers):
    """The shadow-map atlas shape of every producer that has maps."""
    return [t.atlas_shape() for t in producers.values() if hasattr(t, "atlas_shape")]


def charted_metrics(records, asked, note):
    """The metrics to chart: ``asked``, else the defaults of the effects swept; only those some configuration measured.

    An asked-for metric no configuration measured is an error naming the
    ones measured, before any file is written; a default one is left out,
    said in one ``note``.
    """
    from .pipeline.sweep import default_metrics
    from .report.pareto import measured_metrics

    measured = measured_metrics(records)
    wanted = list(dict.fromkeys(asked or default_metrics(records)))
    missing = [m for m in wanted if m not in measured]
    if asked and missing:
        raise HybridError(f"metrics {missing[0]}: {_not_measured(records, missing[0])}; measured: {', '.join(measured) or 'nothing'} (the records are kept)", fields=("metrics",))
    for m in missing:
        note(f"no chart of {m}: {_not_measured(records, m)}")
    return [m for m in wanted if m in measured]


def _not_measured(records, metric):
    """Why ``metric``, which no record measured, has no chart."""
    from .report.pareto import unresolved

    count = unresolved(records, metric)
    return "no configuration measured it" + (f" ({count} of {len(records)} results have it unresolved: a finer truth resolves it)" if count else "")


def _refresh_html(folder, staged):
    """index.html of an analysed report ``folder`` again, into ``staged``, showing the charts staged there too."""
    import json

    from .report.html import write_html_report

    metrics = folder / "metrics.json"
    if metrics.is_file():
        images = sorted(path.name for path in folder.glob("*.png"))
        write_html_report(staged, json.loads(metrics.read_text()), images, report_dir=folder)


class _dask_client:
    """A Dask client for ``workers`` N (a local cluster) or a ``scheduler`` address; None for a local loop."""

    def __init__(self, workers, scheduler):
        self.workers, self.scheduler, self.client, self.cluster = workers, scheduler, None, None

    def __enter__(self):
        if not self.workers and not self.scheduler:
            return None
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as err:  # ValueError: not an address (no port, unknown protocol)
                raise HybridError(f"scheduler {self.scheduler}: cannot connect: {err}", fields=("scheduler",)) from None
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True, dashboard_address=None)
            self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
