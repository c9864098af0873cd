"""``hybrid compare``: a buffer from your own renderer, measured against the truth like a built-in technique."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..core.errors import HybridError
from .common import SceneArg, TruthOption, app, overrides, truth_values


@app.command()
def compare(
    scene: SceneArg = "pillars",
    visibility: Annotated[Optional[list[str]], typer.Option("--visibility", help="LIGHT=FILE[:CHANNEL]: your shadow visibility of a light (1 lit, 0 shadowed); .exr, .png or .npy (repeatable).")] = None,
    texels: Annotated[Optional[list[str]], typer.Option("--texels", help="LIGHT=FILE: your shadow map's texel coordinates (u, v) per pixel, .npy (H, W, 2) or .exr (channels u, v), for d; needs --shadow-map.")] = None,
    shadow_map: Annotated[Optional[list[str]], typer.Option("--shadow-map", help="LIGHT=FILE.json: your shadow map's view, projection (4x4, camera.json's conventions) and size in texels.")] = None,
    ao: Annotated[Optional[str], typer.Option("--ao", help="FILE[:CHANNEL]: your ambient occlusion (1 open, 0 occluded).")] = None,
    ao_definition: Annotated[str, typer.Option(help="What your AO estimates: WEIGHTING[,FALLOFF[,RADIUS]], weighting uniform|cosine, falloff none|linear|quadratic; RADIUS defaults to the scene's AO radius (1 for the built-in scenes).")] = "uniform,none",
    name: Annotated[str, typer.Option(help="Your renderer's name in the report (letters, digits, _ and -).")] = "external",
    technique: Annotated[Optional[list[str]], typer.Option("--technique", "-t", help="Built-in techniques to measure beside yours (repeatable) [default: none].")] = None,
    setting: Annotated[Optional[list[str]], typer.Option("--set", help="A built-in technique's option, TECHNIQUE.OPTION=VALUE.")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder [default: reports/SCENE-NAME, beside analyze's reports/SCENE, never replacing it].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's]; your buffers must have it.")] = None,
    skip_registration_check: Annotated[bool, typer.Option(help="Compare the buffers as they are, even if they look flipped or shifted.")] = False,
    seed: Annotated[int, typer.Option(help="Seed of every stochastic estimate.")] = 0,
    truth: Annotated[Optional[list[str]], TruthOption] = None,
    json: Annotated[bool, typer.Option("--json", help="Print the results as JSON on stdout (each result's metrics and times) instead of the table.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress or messages on stderr (the results still go to stdout).")] = False,
    verbose: Annotated[bool, typer.Option("--verbose", "-v", help="Progress lines (never a live bar) that say what each pass does.")] = False,
):
    """Measure buffers rendered outside hybrid: the same comparison as a built-in technique, into the same report.

    Render the exact view of 'hybrid export SCENE' (its camera.json says the
    conventions: row 0 at the top, pixel centres at +0.5). A buffer of
    another size, flipped rows or a shifted view is refused with one line
    naming what differs.
    """
    from .. import api
    from .analyze import Progress, show

    loaded = api.load_scene(scene, resolution)
    out = out or Path("reports") / f"{loaded.name}-{name}"  # beside analyze's reports/SCENE: never replaces it
    with Progress(quiet or json, verbose) as progress:
        report = api.compare_buffers(
            loaded,
            visibility=dict(_pairs(visibility, "--visibility", loaded)),
            ao=ao,
            ao_definition=ao_definition,
            texels=dict(_pairs(texels, "--texels", loaded)),
            shadow_maps=dict(_pairs(shadow_map, "--shadow-map", loaded)),
            name=name,
            techniques=technique or (),
            options=overrides(setting or [], None),
            skip_registration_check=skip_registration_check,
            truth=truth_values(truth),
            seed=seed,
            on_step=progress,
            out=out,
            source=scene,
        )
    show(report, out, json=json, quiet=quiet)


def _pairs(texts, option, loaded):
    """``LIGHT=FILE`` texts as (light, file), the light checked against the scene's."""
    lights = {light.name for light in loaded.lights}
    for text in texts or []:
        light, sep, spec = text.partition("=")
        if not sep or not spec or light not in lights:
            raise HybridError(f"{option} {text}: expected LIGHT=FILE with LIGHT one of {', '.join(sorted(lights))}")
        yield light, spec
