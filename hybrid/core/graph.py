"""The pass graph: passes declare what they read and write; the planner runs only what is needed.

A :class:`Pass` names its input and output *resources* (``gbuffer.position``,
``shadow_map:sun.visibility``, ``truth:sun.visibility``, ...; the same names
as the EXR layers and metrics.json keys). :func:`plan` takes every pass that
*could* run and the resources the user asked for, walks back from those to
the passes that produce them, and returns only that closure in dependency
order, each step with the reason it is there. A pass nobody needs is never
executed. Modelled on Falcor's render-graph compiler.
"""

from dataclasses import dataclass, field
from enum import Enum

from .errors import HybridError
from .timing import measure


METRICS = "metrics"


class Deferred:
    """An output a pass hands back unevaluated; the runner computes it after the pass is timed.

    For work that belongs to the analysis, not to the technique: reading a
    render target back to the CPU is what hybrid needs in order to compare,
    a renderer never does it, so it must not count in the technique's time.
    """

    def __init__(self, compute):
        self.compute = compute


def resolve(outputs):
    """``outputs`` with every :class:`Deferred` value computed."""
    return {name: value.compute() if isinstance(value, Deferred) else value for name, value in outputs.items()}


def run_pass(pass_, frame, inputs):
    """Run one pass outside a plan (benchmarks, tests): its outputs with deferred ones computed."""
    return resolve(pass_.execute(frame, inputs))


class PlanError(HybridError):
    """The requested outputs cannot be produced by the available passes."""


class Accounting(Enum):
    """How a pass's time is accounted for, and whether a sweep may reuse its outputs.

    ====================  ======================================================
    member                meaning
    ====================  ======================================================
    ``RENDER``            the technique's own work: warm-up, then the median of
                          repeats; its time is the result's cost
    ``SCENE_RENDER``      raster work that depends on the scene only (the
                          G-buffer, a z-fill): timed like ``RENDER``, reused
    ``SETUP``             preparation a real renderer does otherwise (a CPU fit
                          over read-back points): timed once, reported apart
    ``SCENE_SETUP``       building a scene approximation (a distance field, a
                          voxel pyramid): timed once, reported as setup,
                          reused by every sweep setting
    ``TRUTH``             ray tracing that depends on the scene only: timed once
                          as the truth's cost, reused by every sweep setting
    ``SCENE``             other scene-only work (G-buffer checks, receivers,
                          mesh adjacency): reused, no cost
    ``ANALYSIS``          the comparison: runs every time, no cost
    ====================  ======================================================
    """

    RENDER = "render"
    SCENE_RENDER = "scene render"
    SETUP = "setup"
    SCENE_SETUP = "scene setup"
    TRUTH = "truth"
    SCENE = "scene"
    ANALYSIS = "analysis"

    @property
    def is_cost(self):
        return self in (Accounting.RENDER, Accounting.SCENE_RENDER, Accounting.TRUTH)

    @property
    def repeats(self):
        return self in (Accounting.RENDER, Accounting.SCENE_RENDER)

    @property
    def reusable(self):
        return self in (Accounting.SCENE_RENDER, Accounting.SCENE_SETUP, Accounting.TRUTH, Accounting.SCENE)

    @property
    def is_setup(self):
        return self in (Accounting.SETUP, Accounting.SCENE_SETUP)


class Pass:
    """One step of the computation.

    Subclasses set ``name`` (unique), ``inputs`` and ``outputs`` (resource
    names, :mod:`hybrid.core.names`) in ``__init__`` and implement
    :meth:`execute`, which receives a dict of its inputs and returns a dict
    of exactly its outputs. Declaring is cheap and free of side effects; all
    work happens in ``execute``.
    """

    name = "pass"
    inputs = ()
    outputs = ()
    description = ""
    # The metrics.json result this pass reports to (e.g. "shadow_map:sun"),
    # and how its time counts (see Accounting).
    result = None
    accounting = Accounting.ANALYSIS
    # True for a pass that depends on the scene and its own name alone (a scene
    # approximation several techniques read): passes of one name are one pass.
    shared = False
    # Settings this pass derives from the scene where no option gives them, each
    # a sentence with its value and where it came from (hybrid plan, the report).
    derived = ()

    def options(self):
        """The options this pass runs with, as plain data (goes into metrics.json)."""
        return {}

    def execute(self, frame, inputs):
        """Return a dict of this pass's outputs (values may be :class:`Deferred`); summary numbers may go under :data:`METRICS`."""
        raise NotImplementedError


@dataclass
class Step:
    """A pass in a plan, with why it is needed."""

    pass_: Pass
    needed_for: list = field(default_factory=list)  # (resource, consumer) pairs

    def reason(self):
        """``the report (a, b); pass1, pass2``: requested outputs first, then the passes that read this one."""
        outputs = [resource for resource, consumer in self.needed_for if consumer == "output"]
        consumers = list(dict.fromkeys(consumer for _, consumer in self.needed_for if consumer != "output"))
        parts = [f"the report ({', '.join(outputs)})"] if outputs else []
        return "; ".join(parts + consumers)


@dataclass
class Plan:
    steps: list
    requested: tuple

    def describe(self, effects=None):
        """One entry per step: the pass, [the effect it serves], what it does, and what needs it."""
        effects = effects or {}
        lines = []
        for i, step in enumerate(self.steps, 1):
            effect = f" [{effects[step.pass_.name]}]" if step.pass_.name in effects else ""
            lines.append(f"{i}. {step.pass_.name}{effect}: {step.pass_.description}")
            lines.append(f"   needed by: {step.reason()}")
            lines.extend(f"   derived: {setting}" for setting in step.pass_.derived)
        return "\n".join(lines)

    def derived(self):
        """``passes: setting`` for every setting the planned passes derive from the scene (:attr:`Pass.derived`), each once, in plan order."""
        by_setting = {}
        for step in self.steps:
            for setting in step.pass_.derived:
                by_setting.setdefault(setting, []).append(step.pass_.name)
        return [f"{', '.join(passes)}: {setting}" for setting, passes in by_setting.items()]


def plan(passes, requested):
    """The passes needed for ``requested`` resources, producers before consumers."""
    producers = _producers(passes)
    steps = {}
    order = []
    state = {}  # pass name -> "visiting" | "done", for cycle detection

    def visit(pass_, chain):
        status = state.get(pass_.name)
        if status == "done":
            return
        if status == "visiting":
            cycle = chain[chain.index(pass_.name) :] + [pass_.name]
            raise PlanError(f"the passes form a cycle: {' -> '.join(cycle)}")
        state[pass_.name] = "visiting"
        for resource in pass_.inputs:
            producer = _producer_of(resource, producers, needed_by=pass_.name)
            steps.setdefault(producer.name, Step(producer)).needed_for.append((resource, pass_.name))
            visit(producer, chain + [pass_.name])
        state[pass_.name] = "done"
        order.append(pass_.name)

    for resource in requested:
        producer = _producer_of(resource, producers, needed_by="the requested outputs")
        steps.setdefault(producer.name, Step(producer)).needed_for.append((resource, "output"))
        visit(producer, [])
    return Plan(steps=[steps[name] for name in order], requested=tuple(requested))


def _producers(passes):
    producers = {}
    names = set()
    for pass_ in passes:
        if pass_.name in names:
            raise PlanError(f"two passes are both called '{pass_.name}'")
        names.add(pass_.name)
        for resource in pass_.outputs:
            if resource in producers:
                raise PlanError(f"'{resource}' is written by both {producers[resource].name} and {pass_.name}")
            producers[resource] = pass_
    return producers


def _producer_of(resource, producers, needed_by):
    if resource not in producers:
        raise PlanError(f"no pass produces '{resource}', needed by {needed_by}")
    return producers[resource]


@dataclass
class RunResult:
    resources: dict
    timings: dict  # pass name -> hybrid.core.timing.Timing
    metrics: dict  # pass name -> the summary numbers it reported


def execute(plan_, frame, *, repeats=3, on_step=None, reuse=None):
    """Run a plan's passes in order; ``on_step(index, total, pass_)`` reports progress.

    Each pass is timed by :func:`hybrid.core.timing.measure`: a
    :attr:`Accounting.RENDER` pass runs once to warm up and then ``repeats``
    more times (the median counts); other passes run once. ``reuse`` (a dict
    kept by the caller) holds the outputs of reusable passes (those that
    depend on the scene only, like the truth): a later run with the same dict
    takes them from there instead of computing them again.
    """

    resources, timings, metrics = {}, {}, {}
    for index, step in enumerate(plan_.steps):
        pass_ = step.pass_
        if on_step is not None:
            on_step(index, len(plan_.steps), pass_)
        if reuse is not None and pass_.accounting.reusable and pass_.name in reuse:
            outputs, timings[pass_.name], metrics[pass_.name] = reuse[pass_.name]
            resources.update(outputs)
            continue
        inputs = {name: resources[name] for name in pass_.inputs}
        outputs, timing = measure(
            lambda: pass_.execute(frame, inputs),
            repeats=repeats if pass_.accounting.repeats else 0,
            ctx=lambda: frame.open_gl,  # read at each run: a pass may open the context itself
        )
        timings[pass_.name] = timing
        outputs = resolve(outputs)
        metrics[pass_.name] = outputs.pop(METRICS, {})
        missing = set(pass_.outputs) - set(outputs)
        if missing:
            raise RuntimeError(f"pass {pass_.name} did not produce {sorted(missing)}")
        resources.update(outputs)
        if reuse is not None and pass_.accounting.reusable:
            reuse[pass_.name] = (outputs, timing, metrics[pass_.name])
    return RunResult(resources=resources, timings=timings, metrics=metrics)
