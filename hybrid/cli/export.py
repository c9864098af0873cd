"""``hybrid export``: the scene, camera, lights and G-buffer, for rendering the same view elsewhere."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from .common import SceneArg, app


@app.command()
def export(
    scene: SceneArg = "pillars",
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Folder [default: reports/SCENE/export].")] = None,
    resolution: Annotated[Optional[str], typer.Option(help="Image size WIDTHxHEIGHT [default: the scene's].")] = None,
):
    """Write scene.glb and scene.ply (triangles), camera.json (matrices, lights, conventions), gbuffer.exr and scene.toml.

    Render your technique with exactly this camera and resolution, then
    measure it with 'hybrid compare SCENE --visibility LIGHT=FILE'.
    """
    from ..external.export import export_scene
    from ..pipeline.frame import Frame
    from ..core.graph import run_pass
    from ..raster.gbuffer import GBufferPass
    from ..core.errors import HybridError
    from ..scene.source import load_scene

    loaded = load_scene(scene, resolution)
    out = out or Path("reports") / loaded.name / "export"
    if out.exists() and not out.is_dir():
        raise HybridError(f"--out {out}: exists and is not a folder; choose another --out")
    gbuffer = run_pass(GBufferPass(), Frame(loaded), {})
    for path in export_scene(loaded, out, gbuffer):
        print(path)
