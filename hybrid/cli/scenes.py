"""``hybrid scenes``: the built-in scenes, one line each."""

from .common import app


@app.command()
def scenes():
    """List the built-in scenes."""
    from ..scene.builtin import BUILTIN_SCENES, DEFAULT_SCENE

    width = max(len(name) for name in BUILTIN_SCENES)
    for name, (description, _) in BUILTIN_SCENES.items():
        default = " [default]" if name == DEFAULT_SCENE else ""
        print(f"{name:<{width}}  {description}{default}")
