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

from .errors import HybridError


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


class Pass:
    """One step of the computation.

    Subclasses set ``name`` (unique), ``inputs`` and ``outputs`` (resource
    names) in ``__init__`` and implement :meth:`execute`, which receives a
    dict of its inputs and returns a dict of exactly its outputs. Declaring
    is cheap and free of side effects; all work happens in ``execute``.
    """

    name = "pass"
    inputs = ()
    outputs = ()
    description = ""
    uses_gl = False
    # The metrics.json result this pass reports to (e.g. "shadow_map:sun");
    # whether its time is part of that result's cost (a technique's own work,
    # not the analysis around it); and whether it is cheap enough to be timed
    # as the median of repeats after a warm-up run.
    result = None
    counts_as_cost = False
    setup = False  # preparation a real renderer does differently: timed, reported apart from the cost
    repeat_for_timing = False
    # True for passes whose outputs depend on the scene alone (G-buffer,
    # truth): a sweep computes them once and reuses them for every setting.
    reusable = False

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

    def describe(self):
        lines = []
        for i, step in enumerate(self.steps, 1):
            lines.append(f"{i}. {step.pass_.name}: {step.pass_.description}")
            lines.append(f"   needed by: {step.reason()}")
        return "\n".join(lines)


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
    timings: dict  # pass name -> hybrid.timing.Timing
    metrics: dict  # pass name -> the summary numbers it reported


def execute(plan_, frame, *, repeats=3, on_step=None, reuse=None):
    """Run a plan's passes in order; ``on_step(index, total, pass_)`` reports progress.

    Each pass is timed by :func:`hybrid.timing.measure`: a pass marked
    ``repeat_for_timing`` runs once to warm up and then ``repeats`` more
    times (the median counts); other passes run once. ``reuse`` (a dict kept
    by the caller) holds the outputs of passes marked ``reusable`` (those that
    depend on the scene only, like the truth): a later run with the same dict
    takes them from there instead of computing them again.
    """
    from .timing import measure

    resources, timings, metrics = {}, {}, {}
    for index, step in enumerate(plan_.steps):
        pass_ = step.pass_
        if on_step is not None:
            on_step(index, len(plan_.steps), pass_)
        if reuse is not None and pass_.reusable and pass_.name in reuse:
            outputs, timings[pass_.name], metrics[pass_.name] = reuse[pass_.name]
            resources.update(outputs)
            continue
        inputs = {name: resources[name] for name in pass_.inputs}
        outputs, timing = measure(
            lambda: pass_.execute(frame, inputs),
            repeats=repeats if pass_.repeat_for_timing else 0,
            ctx=frame.gl if pass_.uses_gl else None,
        )
        timings[pass_.name] = timing
        outputs = resolve(outputs)
        metrics[pass_.name] = outputs.pop(METRICS, {})
        missing = set(pass_.outputs) - set(outputs)
        if missing:
            raise RuntimeError(f"pass {pass_.name} did not produce {sorted(missing)}")
        resources.update(outputs)
        if reuse is not None and pass_.reusable:
            reuse[pass_.name] = (outputs, timing, metrics[pass_.name])
    return RunResult(resources=resources, timings=timings, metrics=metrics)
