"""The techniques, by family; :func:`registered` imports every module so that each registers itself.

Adding a technique is adding a module to a family's folder (or a new family
folder) plus its shader and tests; see docs/adding-a-technique.md.
"""

import importlib
import math
import pkgutil
from dataclasses import fields
from functools import cache

from .technique import TECHNIQUES, Technique, option, register

__all__ = ["TECHNIQUES", "Technique", "option", "register", "load_all", "registered", "resolve", "options_help", "parse_setting"]


ENTRY_POINT_GROUP = "hybrid.techniques"


@cache  # once a process: what is installed does not change while it runs, and a scan costs 7 ms (a sweep parses every value)
def load_all():
    """Import every module of every family, then every packaged technique, so that each registers itself.

    A package adds techniques by naming a module in the ``hybrid.techniques``
    entry point group (``[project.entry-points."hybrid.techniques"]`` in its
    pyproject.toml); importing the module registers them.
    """
    from importlib.metadata import entry_points

    for module in pkgutil.walk_packages(__path__, prefix=f"{__name__}."):
        importlib.import_module(module.name)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        entry.load()


def resolve(names):
    """Technique names with every path to a ``.glsl`` file registered as its user technique's name."""
    from .user_shader import register_user_shader

    return [register_user_shader(name) if name.endswith(".glsl") else name for name in names]


def registered():
    """The built-in and packaged technique classes, in report order (their ``order``, then name).

    A user's shader file (:func:`resolve`) is known by name once registered,
    but is no default: it runs only where it is asked for.
    """
    load_all()
    return sorted((cls for cls in TECHNIQUES.values() if getattr(cls, "source", None) is None), key=lambda cls: (cls.order, cls.name))


def options_help():
    """Lines documenting every registered technique's options; options several share are listed once."""
    rows = {}  # (option, default, help) -> technique names
    for cls in registered():
        for f in fields(cls.Options):
            rows.setdefault((f.name, f.default, f.metadata.get("help", "")), []).append(cls.name)
    return [f"{option} (default {default}; {', '.join(names)}): {text}" for (option, default, text), names in rows.items()]


def parse_setting(text):
    """``"pssm.splits=4"`` -> ("pssm", "splits", 4), the value typed as the option's default."""
    load_all()
    target, sep, raw = text.partition("=")
    name, dot, key = target.strip().partition(".")
    if not sep or not dot:
        raise ValueError(f"{text}: expected TECHNIQUE.OPTION=VALUE, e.g. pssm.splits=4")
    if name not in TECHNIQUES:
        raise ValueError(f"{text}: unknown technique '{name}' (known: {', '.join(TECHNIQUES)})")
    known = {f.name: f for f in fields(TECHNIQUES[name].Options)}
    if key not in known:
        raise ValueError(f"{text}: {name} has no option '{key}' (options: {', '.join(known)})")
    return name, key, typed_value(raw.strip(), known[key], text)


def typed_value(raw, f, text):
    """``raw`` converted to the type of dataclass field ``f``'s default (a float where it is None)."""
    kind = type(f.default) if f.default is not None else float
    if kind is bool:
        words = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}
        if raw.lower() not in words:
            raise ValueError(f"{text}: '{raw}' is not true or false")
        return words[raw.lower()]
    try:
        value = kind(raw)
    except ValueError:
        raise ValueError(f"{text}: '{raw}' is not a valid {kind.__name__}") from None
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{text}: '{raw}' is not a finite number")
    return value
