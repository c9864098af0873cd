"""The comparison of a result with its truth: one comparison per result kind.

A comparison is a function ``compare(result, graph)``, registered for its
kind (:mod:`hybrid.core.results`) with :func:`compares`, that adds to the
analysis graph the passes comparing ``result`` with its truth and requests
the layers a report shows. ``graph`` (:class:`hybrid.pipeline.analysis.GraphBuilder`)
hands out the truths, which the analysis owns: one per light, one per AO
definition. ``hard_shadow`` (error classes, d, shading) and
``ambient_occlusion`` (estimator error, definitional bias, halos, SSIM, FLIP)
compare whatever produced the result: a built-in technique, a user's shader,
a buffer from another renderer. A new kind adds a module here; nothing here
imports a technique or a GL module.
"""

import importlib
import pkgutil

COMPARISONS = {}
TRUTHS = {}  # effect -> a function(graph) requesting that effect's truths alone (a truth-only run)


def compares(kind):
    """Decorator: the decorated function is the comparison of results of type ``kind``."""

    def register(compare):
        COMPARISONS[kind] = compare
        return compare

    return register


def truths_of(effect):
    """Decorator: the decorated function requests the truths of ``effect`` with nothing to compare (``-t truth``)."""

    def register(request):
        TRUTHS[effect] = request
        return request

    return register


def load_all():
    """Import every comparison module, so that each registers itself."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")


def request_truths(effect, graph):
    """Request the truths of ``effect`` alone, as :func:`truths_of` registered them."""
    load_all()
    TRUTHS[effect](graph)


def comparison_for(result):
    """The comparison registered for ``result``'s kind."""
    load_all()
    try:
        return COMPARISONS[type(result)]
    except KeyError:
        raise TypeError(f"no comparison is registered for results of kind {type(result).__name__}") from None
