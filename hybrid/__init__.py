"""hybrid: real-time shadows and ambient occlusion, measured against ray-traced truth.

The public Python API (docs/api.md) is the names of ``__all__``: load a
scene, analyse it, compare your own buffers, sweep options, hold a baseline
(:mod:`hybrid.api`), and the scene model to build a scene in code. They are
imported on first use, so ``import hybrid`` (and ``hybrid --help``) stays
cheap: no GL, Embree or numba until a name is asked for.
"""

__version__ = "0.1.0"

#: Each public name and the module that defines it.
_PUBLIC = {
    "load_scene": "hybrid.api",
    "analyze": "hybrid.api",
    "compare_buffers": "hybrid.api",  # not `compare`: hybrid.compare is the comparisons package
    "sweep": "hybrid.api",
    "regress": "hybrid.api",
    "Report": "hybrid.api",
    "Result": "hybrid.api",
    "Sweep": "hybrid.api",
    "Regression": "hybrid.api",
    "Scene": "hybrid.scene.model",
    "Mesh": "hybrid.scene.model",
    "Camera": "hybrid.scene.model",
    "DirectionalLight": "hybrid.scene.model",
    "PointLight": "hybrid.scene.model",
    "SpotLight": "hybrid.scene.model",
    "AreaLight": "hybrid.scene.model",
    "HybridError": "hybrid.core.errors",
}

__all__ = list(_PUBLIC)


def __getattr__(name):
    """A public name, imported from its module the first time it is asked for."""
    if name not in _PUBLIC:
        raise AttributeError(f"module 'hybrid' has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(_PUBLIC[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *__all__})
