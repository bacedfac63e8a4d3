"""Simulated human partners (plugins/humans): full trials, fairness, costs, talk, populations."""

from __future__ import annotations

from dataclasses import replace
from statistics import mean

import pytest
from helpers import built_in_pm
from hrtml_plugins.humans import (
    FollowerHuman,
    GreedyHuman,
    HumanFactory,
    Participant,
    PopulationSpec,
    SimHuman,
    build_human,
    sample_population,
)
from hrtml_plugins.humans.phrasings import NO, PERSONAS, PHRASINGS, WHEN, YES
from hrtml_plugins.llm_backends.rules.understand import understand
from pydantic import ValidationError

from hrtml_core.framework.humans import HumanSource, HumanView, RobotMessage
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen import Kitchen, load_layout
from hrtml_core.plugins import get_plugin_manager
from hrtml_core.store import Store

LAYOUTS = ("easy", "medium", "hard", "cramped_room")
MODES = ("inactive", "passive", "active", "superactive")
MODELS = ("greedy", "follower", "sim")


def trial(model: str, layout: str = "easy", mode: str = "inactive", seed: int = 0,
          params: dict | None = None, store: Store | None = None, human=None):
    lay = load_layout(layout)
    pm = get_plugin_manager(load_entry_points=False)
    human = human or build_human(model, lay, seed, params, pm=pm)
    session = Session(SessionConfig(layout=layout, mode=mode, human=model, seed=seed), human,
                      pm=built_in_pm(), sink=store)
    return session, session.run(), human


# ---------------------------------------------------------------- plugin --

def test_register_human_models_registers_the_three_models(pm):
    reg = pm.registry("human_model")
    assert {"greedy", "follower", "sim"} <= set(reg.names())
    lay = load_layout("easy")
    for name in MODELS:
        factory: HumanFactory = reg.get(name)
        human = factory(lay, lay.seats.human, 3, None)
        assert isinstance(human, HumanSource)
        assert human.chef == lay.seats.human


def test_models_refuse_unknown_params():
    lay = load_layout("easy")
    with pytest.raises(ValueError, match="takes no params"):
        GreedyHuman(lay, 0, 0, {"skill": 1})
    with pytest.raises(ValueError, match="takes no params"):
        FollowerHuman(lay, 0, 0, {"x": 1})
    with pytest.raises(ValidationError):
        SimHuman(lay, 0, 0, {"skil": 0.5})
    with pytest.raises(ValidationError):
        SimHuman(lay, 0, 0, {"skill": 1.5})


# --------------------------------------------------------- whole trials --

@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("model", MODELS)
def test_every_model_plays_every_mode_through_a_real_session(model, layout):
    for mode in MODES:
        session, summary, _ = trial(model, layout, mode, seed=1)
        assert summary.status == "finished"
        assert summary.ticks == session.ticks_total
        assert summary.score >= 0


def test_greedy_and_robot_serve_soups_on_easy():
    _, summary, human = trial("greedy", "easy", "inactive")
    assert summary.soups >= 3 and summary.score >= 3 * 53
    assert human.said == []


def test_greedy_on_cramped_room_over_ten_seeds(capsys):
    scores = [trial("greedy", "cramped_room", "inactive", seed=s)[1].score for s in range(10)]
    with capsys.disabled():
        print(f"\ngreedy + robot, cramped_room, inactive, seeds 0..9: {scores} "
              f"mean {mean(scores):.1f}")
    assert min(scores) > 0
    assert mean(scores) >= 200  # the benchmark target is 220; see docs/humans.md


def test_greedy_never_chats_and_leaves_suggestions_unanswered():
    _, summary, human = trial("greedy", "easy", "active")
    assert summary.human_messages == 0 and human.said == []
    assert any(m.kind == "suggestion" for m in human.heard)


def _human_events(store: Store, trial_id: int, chef: int) -> list:
    return [e for e in store.events(trial_id) if e.chef == chef]


def test_follower_does_nothing_useful_without_instructions(tmp_path):
    store = Store(tmp_path / "f.db")
    _, summary, human = trial("follower", "easy", "passive", store=store)
    assert _human_events(store, summary.trial_id, human.chef) == []
    assert human.said == []


def test_follower_serves_when_instructions_are_shown(tmp_path):
    store = Store(tmp_path / "f.db")
    _, passive, _ = trial("follower", "easy", "passive")
    _, summary, human = trial("follower", "easy", "superactive", store=store)
    kinds = {e.kind for e in _human_events(store, summary.trial_id, human.chef)}
    assert {"picked", "added_to_pot"} <= kinds
    assert summary.soups >= 3 and summary.score > passive.score


def test_follower_says_yes_to_suggestions_and_never_mind_once_to_questions():
    lay = load_layout("easy")
    f = FollowerHuman(lay, lay.seats.human, 0)
    view = HumanView(layout=lay, state=Kitchen(lay).reset(), chef=f.chef, tick=0,
                     costs=None, conversation_open=True)  # type: ignore[arg-type]
    f.hear(RobotMessage(0, "suggestion", "Shall we do that?", awaiting=True))
    assert f.take_messages(view) == ["yes"]
    assert f.take_messages(view) == []  # answered once
    f.hear(RobotMessage(1, "question", "What do you mean?", awaiting=True))
    assert f.take_messages(view) == ["never mind"]
    f.hear(RobotMessage(2, "question", "What do you mean?", awaiting=True))
    assert f.take_messages(view) == []  # no loop of "never mind"


# ------------------------------------------------------------- fairness --

class Trap:
    """A suggested subtask that fails the test when anything reads it."""

    def __getattr__(self, name: str):
        raise AssertionError(f"read view.suggested.{name} while no instruction was shown")


class TrapViews:
    """Wraps a human: whenever no instruction is shown, `suggested` is a trap."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.shown = 0

    def _guard(self, view: HumanView) -> HumanView:
        if view.instruction is None:
            return replace(view, suggested=Trap())
        self.shown += 1
        return view

    def act(self, view: HumanView) -> str:
        return self.inner.act(self._guard(view))

    def take_messages(self, view: HumanView) -> list[str]:
        return self.inner.take_messages(self._guard(view))

    def hear(self, message: RobotMessage) -> None:
        self.inner.hear(message)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("mode", ["passive", "superactive"])
def test_no_model_reads_suggested_unless_the_instruction_is_shown(model, mode, pm):
    lay = load_layout("easy")
    params = {"skill": 0.7, "compliance": 0.5, "initiative": 0.3} if model == "sim" else None
    wrapped = TrapViews(build_human(model, lay, 2, params, pm=pm))
    _, summary, _ = trial(model, "easy", mode, seed=2, human=wrapped)
    assert summary.status == "finished"
    assert (wrapped.shown > 0) == (mode == "superactive")


def test_follower_acts_on_suggested_only_when_it_was_shown(pm):
    lay = load_layout("easy")
    session = Session(SessionConfig(layout="easy", mode="inactive"), GreedyHuman(lay, 0, 0),
                      pm=built_in_pm())
    session.start()
    view = session.human_view()
    target = view.graph.ready()[-1]
    follower = FollowerHuman(lay, lay.seats.human, 0)
    follower.act(replace(view, suggested=target, instruction=None))
    assert follower.current is None  # not shown: the follower waits
    follower.act(replace(view, suggested=target, instruction="Please get an onion."))
    assert follower.current == target.id


# ------------------------------------------------------------------ sim --

def test_sim_is_deterministic_per_seed():
    def run(seed: int):
        actions: list[str] = []
        lay = load_layout("cramped_room")
        human = SimHuman(lay, lay.seats.human, seed, {"initiative": 0.3})
        original = human.act
        human.act = lambda view: actions.append(original(view)) or actions[-1]
        _, summary, _ = trial("sim", "cramped_room", "active", seed=seed, human=human)
        return actions, human.said, summary.score

    first, again, other = run(5), run(5), run(6)
    assert first == again
    assert first[0] != other[0]


def test_reading_robot_messages_costs_ticks(pm):
    lay = load_layout("easy")
    sim = SimHuman(lay, lay.seats.human, 0, {"skill": 1.0, "reading_ticks": 3})
    session = Session(SessionConfig(layout="easy", mode="inactive"), sim, pm=built_in_pm())
    session.start()
    view = session.human_view()
    sim.hear(RobotMessage(0, "reply", "Okay."))
    assert [sim.act(view) for _ in range(3)] == ["stay"] * 3 and sim.lost_ticks == 3
    sim.act(view)
    assert sim.lost_ticks == 3 and sim.current is not None  # reading done: back to work

    def lost(reading: int) -> tuple[int, int]:
        _, summary, human = trial("sim", "easy", "superactive", seed=0,
                                  params={"skill": 1.0, "compliance": 1.0,
                                          "reading_ticks": reading, "initiative": 0.0})
        assert human.lost_ticks + human.reading == len(human.heard) * reading
        return human.lost_ticks, summary.score

    assert lost(0)[0] == 0
    slow_lost, slow_score = lost(6)
    assert slow_lost > 0
    assert slow_score <= lost(0)[1]


def test_sim_follows_instructions_as_often_as_its_compliance():
    _, _, obedient = trial("sim", "easy", "superactive",
                           params={"skill": 1.0, "compliance": 1.0, "reading_ticks": 0})
    _, _, stubborn = trial("sim", "easy", "superactive",
                           params={"skill": 1.0, "compliance": 0.0, "reading_ticks": 0})
    assert obedient.followed > 0 and obedient.ignored == 0
    assert stubborn.followed == 0 and stubborn.ignored > 0


@pytest.mark.parametrize("compliance,words", [(1.0, YES), (0.0, NO)])
def test_sim_answers_suggestions_by_compliance(compliance, words):
    _, _, sim = trial("sim", "easy", "active", params={"compliance": compliance,
                                                       "initiative": 0.0})
    asked = [i for i, m in enumerate(sim.heard) if m.kind == "suggestion" and m.awaiting]
    assert asked, "the active mode made no suggestion to answer"
    assert sim.said and all(text in words for text in sim.said)
    ack = sim.heard[asked[0] + 1].text
    assert ("updated" in ack or "no longer works" in ack) if compliance else "keep" in ack


def test_sim_talks_only_when_chat_is_allowed():
    _, quiet, sim_quiet = trial("sim", "easy", "inactive", params={"initiative": 1.0})
    _, chatty, sim_chatty = trial("sim", "easy", "passive", params={"initiative": 1.0})
    assert sim_quiet.said == [] and quiet.human_messages == 0
    assert len(sim_chatty.said) >= 3 and chatty.human_messages == len(sim_chatty.said)
    persona_lines = {p.text for p in PHRASINGS if p.persona not in (None, sim_chatty.persona)}
    assert not persona_lines & set(sim_chatty.said)  # keeps to one persona


@pytest.mark.parametrize("layout", LAYOUTS)
def test_every_initiative_phrasing_is_understood_by_the_coordinator(layout):
    lay = load_layout(layout)
    state = Kitchen(lay).reset()
    for phrasing in PHRASINGS:
        assert phrasing.when in WHEN
        for text in (phrasing.text, phrasing.plain):
            u = understand(text, lay, state, lay.robot)
            assert u.query_type != 0, f"{text!r} on {layout}: {u.question}"
    assert {p.persona for p in PHRASINGS if p.kind == "preference"} == set(PERSONAS)


def test_initiative_requests_wait_for_their_situation(pm):
    lay = load_layout("cramped_room")
    view = Session(SessionConfig(layout="cramped_room"), GreedyHuman(lay, 0, 0),
                   pm=built_in_pm()).human_view()
    assert not WHEN["pot_full"](view) and not WHEN["soup_ready"](view)
    sim = SimHuman(lay, lay.seats.human, 0, {"initiative": 1.0})
    said = [sim.initiate(replace(view, tick=t)) for t in range(40)]
    requests = {p.text for p in PHRASINGS if p.when in ("pot_full", "soup_ready")}
    assert not requests & set(said)


# ------------------------------------------------------------ population --

def test_population_is_reproducible_and_within_its_ranges():
    a, b = sample_population(50, seed=7), sample_population(50, seed=7)
    assert a == b
    assert a != sample_population(50, seed=8)
    assert len({p.id for p in a}) == 50
    for p in a:
        assert p.model == "sim"
        assert 0 <= p.params["skill"] <= 1 and 0 <= p.params["compliance"] <= 1
        assert 0 <= p.params["initiative"] <= 1
        assert 1 <= p.params["reading_ticks"] <= 4
    skill = mean(p.params["skill"] for p in a)
    assert 0.6 < skill < 0.82  # Beta(5, 2) has mean 0.71
    assert mean(p.params["initiative"] for p in a) < 0.3  # Beta(1.5, 8): mean 0.16


def test_population_spec_is_validated_and_used():
    spec = PopulationSpec(skill=(50, 1), reading_ticks=(0, 0))
    people = sample_population(5, seed=1, spec=spec)
    assert all(p.params["skill"] > 0.8 and p.params["reading_ticks"] == 0 for p in people)
    with pytest.raises(ValidationError):
        PopulationSpec(skill=(0, 1))
    with pytest.raises(ValidationError):
        PopulationSpec(reading_ticks=(3, 1))
    assert sample_population(0, seed=1) == []


def test_a_sampled_participant_plays_a_trial(pm):
    person = sample_population(3, seed=11)[2]
    assert Participant.model_validate(person.model_dump()) == person
    lay = load_layout("medium")
    human = person.build(lay, seed=4, pm=pm)
    assert isinstance(human, SimHuman) and human.params.skill == person.params["skill"]
    _, summary, _ = trial("sim", "medium", "active", seed=4, human=human)
    assert summary.status == "finished"
