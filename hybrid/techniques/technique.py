"""The technique contract: a technique renders, and declares the kind of result it produces.

A technique is a class registered by name with :func:`register`. It says
which lights it supports, which options it takes (a frozen dataclass whose
fields, made with :func:`option`, are the option keys of metrics.json and of
``--set``), the raster passes it runs (:meth:`Technique.passes`) and the
results they write (:meth:`Technique.results`, kinds of
:mod:`hybrid.core.results`). It never builds a truth or a metric: the analysis
attaches the comparison of each result's kind (:mod:`hybrid.compare`), so
nothing central changes when a technique is added.
"""

import math
from dataclasses import asdict, field, fields, replace

TECHNIQUES = {}


def option(default, help):
    """A technique option: a dataclass field with its one-line meaning (shown by ``--help``)."""
    return field(default=default, metadata={"help": help})


def check_one_of(name: str, value, choices) -> None:
    """Refuse an option ``value`` that is none of ``choices``, by name, listing them (for an Options' ``__post_init__``)."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}, got {value!r}")


def register(cls):
    """Class decorator: make a technique available under ``cls.name``."""
    TECHNIQUES[cls.name] = cls
    return cls


class Technique:
    """Base of the registered techniques.

    Subclasses set ``name``, ``description``, ``effect`` (one of
    :data:`hybrid.core.results.EFFECTS`), ``light_kinds`` and ``Options`` (a frozen
    dataclass with defaults), and implement :meth:`passes` and :meth:`results`.
    """

    name = "technique"
    description = ""
    effect = None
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
        for key, value in sorted(values.items()):  # a NaN compares false with every limit, so no range check would catch it
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{key} must be a finite number, got {value}")
        return cls(replace(cls.Options(), **values))

    def options_dict(self):
        return asdict(self.options)

    def passes(self, scene, settings):
        """The raster passes this technique runs on ``scene`` (their inputs: G-buffer and scene resources)."""
        raise NotImplementedError

    def results(self, scene):
        """What the passes write, as result kinds (:mod:`hybrid.core.results`): the comparison attaches to these."""
        raise NotImplementedError

    def outputs(self, scene):
        """Further layers of its own a report shows (a split index, a volume count); none by default."""
        return ()
