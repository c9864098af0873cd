"""``hybrid export``: the scene, camera, lights and G-buffer, for rendering the same view elsewhere."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import SceneArg, app


@app.command()
def export(
    scene: SceneArg = "pillars",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Folder, replaced whole [default: reports/SCENE-export, beside analyze's reports/SCENE, which replaces its own folder whole].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
):
    """Write scene.glb (a node per mesh, normals, camera, lights), scene.ply, camera.json (matrices, lights, shadow-map frusta, conventions), gbuffer.exr and scene.toml.

    Render your technique with exactly this camera and resolution, then
    measure it with 'hybrid compare SCENE --visibility LIGHT=FILE'.
    'hybrid analyze OUT/scene.glb' gives the same G-buffer and lights.
    """
    from ..core.graph import run_pass
    from ..external.export import export_folder, export_scene
    from .analyze import say_notes
    from ..pipeline.frame import Frame
    from ..raster.gbuffer import GBufferPass
    from ..scene.source import load_scene

    loaded = load_scene(scene, resolution)
    out = export_folder(out or Path("reports") / f"{loaded.name}-export")  # not inside reports/SCENE: analyze replaces that whole
    gbuffer = run_pass(GBufferPass(), Frame(loaded), {})
    written = export_scene(loaded, out, gbuffer)
    say_notes(loaded, False)
    for path in written:
        print(path)
