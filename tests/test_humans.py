"""Simulated human partners (plugins/humans): full trials, fairness, talk, populations.

The sim person's mechanisms one by one are in test_sim_person.py."""

from __future__ import annotations

from dataclasses import replace
from statistics import mean

import pytest
from helpers import built_in_pm
from hrtml_plugins.humans import (
    POPULATION_FILE,
    FollowerHuman,
    GreedyHuman,
    HumanFactory,
    Participant,
    SimHuman,
    SimParams,
    build_human,
    default_population,
    sample_population,
)
from hrtml_plugins.humans.phrasings import PERSONAS, PHRASINGS, WHEN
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

def test_the_view_holds_neither_the_mode_nor_the_managers_pick(pm):
    names = set(HumanView.__dataclass_fields__)
    assert not names & {"mode", "suggested", "feedback_mode", "assignment"}
    session = Session(SessionConfig(layout="easy", mode="superactive"),
                      GreedyHuman(load_layout("easy"), 0, 0), pm=built_in_pm())
    session.start()
    assert "superactive" not in repr(session.human_view().__dict__.keys())


def test_follower_reads_the_instruction_on_screen(pm):
    lay = load_layout("easy")
    session = Session(SessionConfig(layout="easy", mode="inactive"), GreedyHuman(lay, 0, 0),
                      pm=built_in_pm())
    session.start()
    view = session.human_view()
    follower = FollowerHuman(lay, lay.seats.human, 0)
    follower.act(replace(view, instruction=None))
    assert follower.current is None  # nothing on screen: the follower waits
    onion = next(s for s in view.graph.ready() if s.item == "onion")
    cell = lay.position(onion.targets[0]).cell
    follower.act(replace(view, instruction=f"Please get an onion from the onion dispenser "
                                           f"at {cell}."))
    assert follower.current is not None and view.graph.get(follower.current).item == "onion"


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


# ------------------------------------------------------------ population --

def test_population_is_reproducible_and_within_its_ranges():
    a, b = sample_population(50, seed=7), sample_population(50, seed=7)
    assert a == b
    assert a != sample_population(50, seed=8)
    assert len({p.id for p in a}) == 50
    for p in a:
        assert p.model == "sim"
        SimParams.model_validate(p.params)  # every draw is a valid sim
        assert 0 <= p.params["skill"] <= 1 and 0 <= p.params["trust"] <= 1


def test_the_default_population_is_the_fitted_file():
    spec = default_population()
    assert POPULATION_FILE.is_file()
    assert set(spec.params) <= set(SimParams.model_fields)
    people = sample_population(200, seed=3)
    skill = mean(p.params["skill"] for p in people)
    assert abs(skill - spec.params["skill"].beta.mean) < 0.05
    assert sample_population(0, seed=1) == []


def test_a_sampled_participant_plays_a_trial(pm):
    person = sample_population(3, seed=11)[2]
    assert Participant.model_validate(person.model_dump()) == person
    lay = load_layout("medium")
    human = person.build(lay, seed=4, pm=pm)
    assert isinstance(human, SimHuman) and human.params.skill == person.params["skill"]
    _, summary, _ = trial("sim", "medium", "active", seed=4, human=human)
    assert summary.status == "finished"
