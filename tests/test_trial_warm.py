"""Warming a backend for a trial: once, at the start, one request per prompt template,
before the first call; a backend that fails to warm still plays (the first calls pay)."""

from __future__ import annotations

from helpers import Follower, built_in_pm
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.framework.sink import MemorySink
from hrtml_core.reasoning.caller import WARM_ORDER, Reasoner
from hrtml_core.reasoning.prompts import TEMPLATE_NAMES, make_renderer, template_name
from hrtml_core.reasoning.samples import base_situation


class Spy(RulesBackend):
    """Rules' answers, asked like a model (not inline: prompts are rendered for it)."""

    inline = False

    def __init__(self, fail: bool = False) -> None:
        super().__init__()
        self.name = "spy"
        self.log: list[str] = []
        self.warmed: list[list] = []
        self.fail = fail

    def warm(self, requests) -> None:
        self.log.append("warm")
        self.warmed.append(list(requests))
        if self.fail:
            raise RuntimeError("no room for the prefixes")

    def complete(self, request):
        self.log.append(request.kind.value)
        return super().complete(request)


def _trial(backend, seconds: int = 8) -> MemorySink:
    sink = MemorySink()
    Session(SessionConfig(layout="easy", mode="passive", seconds=seconds, prompts="small"),
            Follower("easy"), pm=built_in_pm(), backend=backend, sink=sink).run()
    return sink


def test_a_trial_warms_its_backend_once_before_the_first_call():
    spy = Spy()
    _trial(spy)
    assert spy.log.count("warm") == 1 and spy.log[0] == "warm"
    assert spy.log[1] == "generate_graph" and len(spy.log) > 2
    [requests] = spy.warmed
    names = [template_name(r.kind, r.context.query_type) for r in requests]
    assert sorted(names) == sorted(TEMPLATE_NAMES)  # every template, once
    assert names[0] == "generate_graph"  # the first one a trial needs
    for r in requests:  # rendered for this kitchen, with their static part marked
        assert r.messages and r.messages.static is not None
        assert r.context.kitchen.layout == "easy"
    _trial(spy)  # a second trial warms again (the local backend finds it warm already)
    assert spy.log.count("warm") == 2


def test_warming_changes_no_answer_and_a_failure_is_left_to_the_first_calls():
    answers = []
    for spy in (Spy(), Spy(fail=True)):
        [trial] = _trial(spy).trials
        assert spy.log[0] == "warm" and "generate_graph" in spy.log
        answers.append([(c.kind, c.response) for t in trial.ticks for c in t.calls])
    assert len(answers[0]) > 3
    assert answers[0] == answers[1]


def test_the_reasoner_warms_nothing_without_prompts_or_warm():
    rules = RulesBackend()
    assert Reasoner(rules).warm(base_situation("easy")) == 0  # rules read no prompt

    class Old:  # a backend written before warm() existed
        name, inline = "old", False

        def complete(self, request): ...

    assert Reasoner(Old(), render=make_renderer("small", built_in_pm())).warm(
        base_situation("easy")) == 0
    spy = Spy()
    n = Reasoner(spy, render=make_renderer("small", built_in_pm())).warm(base_situation("easy"))
    assert n == len(WARM_ORDER) == len(TEMPLATE_NAMES) and spy.log == ["warm"]
