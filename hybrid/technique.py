"""The technique registry: how a technique plugs into the pass graph.

A technique is a class registered by name with :func:`register` (its module
lives in :mod:`hybrid.techniques`). It says which lights it supports, which
options it takes (a dataclass whose fields are the option keys of
metrics.json), and, in :meth:`Technique.graph`, every pass it needs with the
outputs a report shows. Families share their comparison passes through a base
class (:class:`hybrid.hard_shadow.HardShadowTechnique`), so nothing central
changes when a technique is added.
"""

from dataclasses import asdict, dataclass, field, fields, replace

from .error_classes import DEFAULT_EDGE_WIDTH

TECHNIQUES = {}


@dataclass(frozen=True)
class Settings:
    """Analysis-wide options every technique's comparison passes share."""

    edge_width: int = DEFAULT_EDGE_WIDTH
    seed: int = 0


def option(default, help):
    """A technique option: a dataclass field with its one-line meaning (shown by ``--help``)."""
    return field(default=default, metadata={"help": help})


def register(cls):
    """Class decorator: make a technique available under ``cls.name``."""
    TECHNIQUES[cls.name] = cls
    return cls


class Technique:
    """Base of the registered techniques.

    Subclasses set ``name``, ``description``, ``light_kinds`` and
    ``Options`` (a frozen dataclass with defaults), and implement
    :meth:`passes` and :meth:`outputs`.
    """

    name = "technique"
    description = ""
    light_kinds = ()
    Options = None
    order = 50  # position in reports and listings; the baseline technique of a family comes first

    def __init__(self, options=None):
        self.options = options if options is not None else self.Options()

    @classmethod
    def supports(cls, light):
        return light.kind in cls.light_kinds

    @classmethod
    def option_names(cls):
        return [f.name for f in fields(cls.Options)]

    @classmethod
    def with_options(cls, **values):
        """An instance whose options are the defaults updated by ``values`` (unknown keys are an error)."""
        unknown = set(values) - set(cls.option_names())
        if unknown:
            raise KeyError(f"{cls.name} has no option {sorted(unknown)}; options: {cls.option_names()}")
        return cls(replace(cls.Options(), **values))

    def options_dict(self):
        return asdict(self.options)

    def graph(self, scene, settings):
        """(passes, requested outputs) of this technique and its comparison with the truth.

        Passes of the same name from several techniques (a light's truth,
        say) must be the same pass; the analysis keeps one.
        """
        raise NotImplementedError


def resource(technique, light, what):
    """Resource name of a per-light result: ``resource('shadow_map', 'sun', 'visibility')``."""
    return f"{technique}:{light}.{what}"


def _load():
    from .techniques import load_all  # late: technique modules import this one

    load_all()


def registered():
    """The registered technique classes, in report order (their ``order``, then name)."""
    _load()
    return sorted(TECHNIQUES.values(), key=lambda cls: (cls.order, cls.name))


def options_help():
    """Lines documenting every registered technique's options; options several share are listed once."""
    rows = {}  # (option, default, help) -> technique names
    for cls in registered():
        for f in fields(cls.Options):
            rows.setdefault((f.name, f.default, f.metadata.get("help", "")), []).append(cls.name)
    return [f"{option} (default {default}; {', '.join(names)}): {text}" for (option, default, text), names in rows.items()]


def parse_setting(text):
    """``"pssm.splits=4"`` -> ("pssm", "splits", 4), the value typed as the option's default."""
    _load()
    target, sep, raw = text.partition("=")
    name, dot, key = target.strip().partition(".")
    if not sep or not dot:
        raise ValueError(f"{text}: expected TECHNIQUE.OPTION=VALUE, e.g. pssm.splits=4")
    if name not in TECHNIQUES:
        raise ValueError(f"{text}: unknown technique '{name}' (known: {', '.join(TECHNIQUES)})")
    known = {f.name: f for f in fields(TECHNIQUES[name].Options)}
    if key not in known:
        raise ValueError(f"{text}: {name} has no option '{key}' (options: {', '.join(known)})")
    return name, key, _typed(raw.strip(), known[key], text)


def _typed(raw, f, text):
    kind = type(f.default) if f.default is not None else float
    if kind is bool:
        words = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}
        if raw.lower() not in words:
            raise ValueError(f"{text}: '{raw}' is not true or false")
        return words[raw.lower()]
    try:
        return kind(raw)
    except ValueError:
        raise ValueError(f"{text}: '{raw}' is not a valid {kind.__name__}") from None
