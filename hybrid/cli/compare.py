"""``hybrid compare``: a buffer from your own renderer, measured against the truth like a built-in technique."""

from dataclasses import replace
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.errors import HybridError
from .common import SceneArg, TruthOption, analysis_settings, app, overrides


@app.command()
def compare(
    scene: SceneArg = "pillars",
    visibility: Annotated[Optional[list[str]], typer.Option("--visibility", help="LIGHT=FILE[:CHANNEL]: your shadow visibility of a light (1 lit, 0 shadowed); .exr, .png or .npy (repeatable).")] = None,
    texels: Annotated[Optional[list[str]], typer.Option("--texels", help="LIGHT=FILE: your shadow map's texel coordinates (u, v) per pixel, .npy (H, W, 2) or .exr (channels u, v), for d; needs --shadow-map.")] = None,
    shadow_map: Annotated[Optional[list[str]], typer.Option("--shadow-map", help="LIGHT=FILE.json: your shadow map's view, projection (4x4, camera.json's conventions) and size in texels.")] = None,
    ao: Annotated[Optional[str], typer.Option("--ao", help="FILE[:CHANNEL]: your ambient occlusion (1 open, 0 occluded).")] = None,
    ao_definition: Annotated[str, typer.Option(help="What your AO estimates: WEIGHTING[,FALLOFF[,RADIUS]], weighting uniform|cosine, falloff none|linear|quadratic.")] = "uniform,none,1",
    name: Annotated[str, typer.Option(help="Your renderer's name in the report (letters, digits, _ and -).")] = "external",
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Built-in techniques to measure beside yours (repeatable) [default: none].")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A built-in technique's option, TECHNIQUE.OPTION=VALUE.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's]; your buffers must have it.")] = None,
    skip_registration_check: Annotated[bool, typer.Option(help="Compare the buffers as they are, even if they look flipped or shifted.")] = False,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate.")] = 0,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress output.")] = False,
):
    """Measure buffers rendered outside hybrid: the same comparison as a built-in technique, into the same report.

    Render the exact view of 'hybrid export SCENE' (its camera.json says the
    conventions: row 0 at the top, pixel centres at +0.5). A buffer of
    another size, flipped rows or a shifted view is refused with one line
    naming what differs.
    """
    import re

    from ..external.buffers import read_buffer, read_shadow_map, read_texels
    from ..external.producer import ExternalProducer
    from ..pipeline.analysis import select_techniques
    from ..scene.source import load_scene
    from .analyze import run_and_report

    if not visibility and not ao:
        raise HybridError("compare: give at least one --visibility LIGHT=FILE or --ao FILE")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", name):
        raise HybridError(f"--name {name!r}: use letters, digits, '_' and '-'")
    loaded = load_scene(scene, resolution)
    shape = (loaded.camera.height, loaded.camera.width)
    buffers = {}
    for text in visibility or []:
        light, sep, spec = text.partition("=")
        if not sep or not spec:
            raise HybridError(f"--visibility {text}: expected LIGHT=FILE[:CHANNEL]")
        if light not in {l.name for l in loaded.lights}:
            raise HybridError(f"--visibility {text}: the scene has no light '{light}' (lights: {', '.join(l.name for l in loaded.lights)})")
        buffers[light] = (spec, read_buffer(spec, shape))
    definition = _definition(ao_definition) if ao else None
    maps = dict(_pairs(shadow_map, "--shadow-map", loaded))
    texel_buffers = {}
    for light, spec in _pairs(texels, "--texels", loaded):
        if light not in maps or light not in buffers:
            raise HybridError(f"--texels {light}={spec}: also give --shadow-map {light}=FILE.json and --visibility {light}=FILE")
        texel_buffers[light] = (spec, read_texels(spec, shape), read_shadow_map(maps[light], loaded.origin))
    producer = ExternalProducer(name, buffers, (ao, read_buffer(ao, shape), definition) if ao else None, texel_buffers)
    producers = {}
    if technique:
        from ..techniques import resolve

        producers = select_techniques(replace(loaded, techniques=tuple(resolve(technique))), overrides(setting or [], None))
    if name in producers:
        raise HybridError(f"--name {name}: a built-in technique has that name; choose another")
    producers[name] = producer
    settings = analysis_settings(loaded, edge_width=2, seed=seed, truth=truth)
    run_and_report(replace(loaded, techniques=tuple(producers)), producers, settings, source=scene, out=out, repeats=0, quiet=quiet, check=None if skip_registration_check else lambda analysis: _check_registration(producer, analysis))


def _pairs(texts, option, loaded):
    """``LIGHT=FILE`` texts as (light, file), the light checked against the scene's."""
    lights = {light.name for light in loaded.lights}
    for text in texts or []:
        light, sep, spec = text.partition("=")
        if not sep or not spec or light not in lights:
            raise HybridError(f"{option} {text}: expected LIGHT=FILE with LIGHT one of {', '.join(sorted(lights))}")
        yield light, spec


def _definition(text):
    from ..core.results import Definition

    try:
        return Definition.parse(text)
    except ValueError as err:
        raise HybridError(f"--ao-definition {err}") from None


def _check_registration(producer, analysis):
    """Each buffer against its truth over the compared pixels: flipped or shifted ones are refused."""
    from ..core import names
    from ..compare.error_classes import NOT_RECEIVER
    from ..external.buffers import check_registration

    layers = analysis.layers
    for light, (spec, values) in producer.visibility.items():
        compared = layers[names.resource(producer.name, "error_class", light)] != NOT_RECEIVER
        check_registration(spec, values, layers[names.truth_visibility(light)], compared)
    if producer.ao is not None:
        spec, values, definition = producer.ao
        compared = (layers[names.COVERAGE] > 0.5) & (layers[names.PRIMARY_AGREEMENT] > 0.5)
        check_registration(spec, values, layers[names.resource(definition.truth, "ao")], compared)
