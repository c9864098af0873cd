"""The techniques, one module each; importing this package registers them all.

Adding a technique is adding a module here (plus its shader and tests):
:func:`load_all` imports every module of the package, and each registers
its class with :func:`hybrid.technique.register`.
"""

import importlib
import pkgutil


def load_all():
    """Import every technique module, so that each registers itself."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
