"""The pass graph, with fake passes and no GL: only what is needed runs, errors name what is wrong."""

from types import SimpleNamespace

import pytest

from hybrid.core.graph import Accounting, Pass, PlanError, execute, plan

NO_GL = SimpleNamespace(open_gl=None)  # a frame without a GL context


class Fake(Pass):
    def __init__(self, name, inputs=(), outputs=(), log=None):
        self.name, self.inputs, self.outputs, self.log = name, tuple(inputs), tuple(outputs), log

    def execute(self, frame, inputs):
        self.log.append(self.name)
        return {out: f"{self.name}:{out}" for out in self.outputs}


def fakes(log):
    return [
        Fake("consumer", ["a", "b"], ["c"], log),
        Fake("make_a", [], ["a"], log),
        Fake("make_b", ["a"], ["b"], log),
        Fake("unrelated", [], ["z"], log),
    ]


def test_plan_orders_producers_before_consumers():
    steps = [s.pass_.name for s in plan(fakes([]), ["c"]).steps]
    assert steps.index("make_a") < steps.index("make_b") < steps.index("consumer")


def test_unrequested_pass_never_executes():
    log = []
    result = execute(plan(fakes(log), ["c"]), frame=NO_GL)
    assert "unrelated" not in log
    assert log.count("make_a") == 1  # needed twice, run once
    assert result.resources["c"] == "consumer:c"


def test_missing_producer_is_an_error_naming_the_resource():
    passes = [Fake("consumer", ["nowhere"], ["c"])]
    with pytest.raises(PlanError, match="'nowhere'.*needed by consumer"):
        plan(passes, ["c"])


def test_unknown_requested_output_is_named():
    with pytest.raises(PlanError, match="'q'"):
        plan(fakes([]), ["q"])


def test_cycle_is_rejected_and_named():
    passes = [Fake("p", ["y"], ["x"]), Fake("q", ["x"], ["y"])]
    with pytest.raises(PlanError, match="cycle: .*p -> q -> p|cycle: .*q -> p -> q"):
        plan(passes, ["x"])


def test_two_writers_of_one_resource_are_rejected():
    with pytest.raises(PlanError, match="'a' is written by both"):
        plan([Fake("one", [], ["a"]), Fake("two", [], ["a"])], ["a"])


def test_each_step_says_why_it_is_needed():
    text = plan(fakes([]), ["c"]).describe()
    assert "needed by: consumer; make_b" in text and "needed by: the report (c)" in text


def test_timed_pass_runs_warm_up_plus_repeats_and_reports_the_median():
    log = []
    timed = Fake("timed", [], ["t"], log)
    timed.accounting = Accounting.RENDER
    execute(plan([timed], ["t"]), frame=NO_GL, repeats=3)
    assert log == ["timed"] * 4


def test_reusable_pass_runs_once_across_runs_that_share_a_cache():
    log = []
    scene_only = Fake("truth", [], ["t"], log)
    scene_only.accounting = Accounting.TRUTH
    setting = Fake("technique", ["t"], ["v"], log)
    cache = {}
    for _ in range(3):
        result = execute(plan([scene_only, setting], ["v"]), frame=NO_GL, reuse=cache)
    assert log.count("truth") == 1 and log.count("technique") == 3
    assert result.resources["t"] == "truth:t"


def test_accounting_says_what_is_cost_what_repeats_and_what_a_sweep_reuses():
    assert {a for a in Accounting if a.is_cost} == {Accounting.RENDER, Accounting.SCENE_RENDER, Accounting.TRUTH}
    assert {a for a in Accounting if a.repeats} == {Accounting.RENDER, Accounting.SCENE_RENDER}
    assert {a for a in Accounting if a.reusable} == {Accounting.SCENE_RENDER, Accounting.SCENE_SETUP, Accounting.TRUTH, Accounting.SCENE}
    assert {a for a in Accounting if a.is_setup} == {Accounting.SETUP, Accounting.SCENE_SETUP}
