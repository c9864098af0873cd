"""The bottom of hybrid, importing nothing of it above: what every other package builds on.

- :mod:`~hybrid.core.graph`: the pass contract (:class:`~hybrid.core.graph.Pass`,
  :class:`~hybrid.core.graph.Accounting`), the planner and the executor;
- :mod:`~hybrid.core.timing`: how a pass is timed;
- :mod:`~hybrid.core.names`: the one grammar of resource names;
- :mod:`~hybrid.core.results`: the result kinds a producer declares and the effects;
- :mod:`~hybrid.core.metrics`: the metric catalogue, every metric a result carries;
- :mod:`~hybrid.core.errors`: the one error a user is shown as a line.

The frame a pass receives (the GL context, the Embree scene) is opened by
the orchestration (:mod:`hybrid.pipeline.frame`); a pass only uses it.
"""
