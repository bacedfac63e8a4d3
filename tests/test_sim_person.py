"""The sim person's mechanisms, one by one (plugins/humans/person.py, knowledge.py, reading.py)."""

from __future__ import annotations

import random
from dataclasses import replace

import pytest
from helpers import built_in_pm, start_view
from hrtml_plugins.humans import SimHuman
from hrtml_plugins.humans.behaviour import Behaviour
from hrtml_plugins.humans.knowledge import Knowledge, Trust, facts_of, layout_facts
from hrtml_plugins.humans.mistakes import YIELD_SECONDS
from hrtml_plugins.humans.person import SLIP
from hrtml_plugins.humans.phrasings import PHRASINGS
from hrtml_plugins.humans.reading import find_step, read_instruction

from hrtml_core.framework.humans import RobotMessage
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.graph.subtask import TaskType
from hrtml_core.kitchen import load_layout

QUIET = {"pace": 0.25, "initiative": 0.0, "reading": 0.1}




def tomato_instruction(lay, view) -> tuple[str, int]:
    step = next(s for s in view.graph.ready() if s.item == "tomato")
    cell = lay.position(step.targets[0]).cell
    return f"Please get a tomato from the tomato dispenser at {cell}.", step.id


# ----------------------------------------------------------- knowledge --

def test_a_correct_instruction_helps_a_sim_who_lacks_the_knowledge():
    lay, view = start_view("hard")
    novice = SimHuman(lay, lay.seats.human, 0, {**QUIET, "knowledge": 0.0, "trust": 1.0})
    assert "recipe:tomato" not in novice.knowledge.known
    for t in range(8):
        novice.act(replace(view, tick=t))
    assert novice.current is None  # it does not know the soup wants a tomato
    text, tomato = tomato_instruction(lay, view)
    novice.hear(RobotMessage(8, "instruction", text))
    for t in range(8, 20):
        novice.act(replace(view, tick=t, instruction=text))
    assert novice.current == tomato and novice.followed == 1


def test_the_same_instruction_costs_a_sim_who_has_the_knowledge():
    lay, view = start_view("hard")
    text, _ = tomato_instruction(lay, view)

    def run(told: bool) -> tuple[list[str], int | None, int]:
        expert = SimHuman(lay, lay.seats.human, 0, {**QUIET, "knowledge": 1.0, "skill": 1.0,
                                                    "trust": 1.0})
        if told:
            expert.hear(RobotMessage(0, "instruction", text))
        acts = [expert.act(replace(view, tick=t, instruction=text if told else None))
                for t in range(6)]
        return acts, expert.current, expert.lost_ticks

    alone, pick_alone, lost_alone = run(False)
    told, _pick_told, lost_told = run(True)
    assert pick_alone is not None  # it finds work by itself
    assert lost_told > lost_alone == 0  # reading the instruction is time it stands still
    assert told.count("stay") > alone.count("stay")


def test_doing_a_step_teaches_it_and_earlier_trials_teach_the_rest():
    lay = load_layout("hard")
    rng = random.Random(0)
    first = [len(Knowledge.draw(lay, 0.0, 0.5, 0, rng).known) for _ in range(50)]
    later = [len(Knowledge.draw(lay, 0.0, 0.5, 4, rng).known) for _ in range(50)]
    assert sum(first) == 0 and sum(later) > 0.8 * 50 * len(layout_facts(lay))
    k = Knowledge(set(), relevant=frozenset(layout_facts(lay)))
    step = next(s for s in start_view("hard")[1].graph.subtasks if s.item == "tomato")
    assert not k.knows(facts_of(step, lay))
    k.learn(facts_of(step, lay))
    assert k.knows(facts_of(step, lay)) and "recipe:tomato" in k.learned
    # a single-ingredient soup has no recipe fact to miss
    assert not any(f.startswith("recipe:") for f in layout_facts(load_layout("easy")))


# -------------------------------------------------------------- trust --

def test_a_wrong_instruction_lowers_trust():
    lay, view = start_view("easy")
    sim = SimHuman(lay, lay.seats.human, 0, {**QUIET, "trust": 0.8})
    text = "Please get a tomato from the tomato dispenser at (3, 3)."  # no such step
    sim.hear(RobotMessage(0, "instruction", text))
    sim.act(replace(view, instruction=text))
    assert sim.trust.value < 0.8 and sim.trust.bad == 1


def test_advice_that_comes_to_nothing_lowers_trust_and_good_advice_raises_it():
    t = Trust(0.5, 0.3)
    t.proved_right()
    assert t.value == pytest.approx(0.65)
    t.proved_wrong()
    assert t.value == pytest.approx(0.65 * 0.4)
    rng = random.Random(1)
    assert sum(Trust(0.9, 0.3).follows(rng) for _ in range(1000)) > \
        sum(Trust(0.2, 0.3).follows(rng) for _ in range(1000))


# ------------------------------------------------------------ reading --

def test_reading_time_grows_with_length_and_load():
    lay, view = start_view("easy")
    sim = SimHuman(lay, lay.seats.human, 0, {**QUIET, "reading": 0.2})
    short, long = "Okay.", ("You could leave the onions on the counter at (2, 2) and I take "
                            "them from there: about 4 steps less each time. Shall we do that?")
    assert sim.reading_ticks(long) > sim.reading_ticks(short) > 0
    hard = SimHuman(load_layout("hard"), lay.seats.human, 0,
                    {**QUIET, "reading": 0.2, "skill": 0.1})
    assert hard.reading_ticks(long) > sim.reading_ticks(long)  # over their head: slower
    sim.hear(RobotMessage(0, "reply", long))
    assert sim.busy == sim.lost_ticks == sim.reading_ticks(long)
    assert [sim.act(replace(view, tick=t)) for t in range(sim.busy)] == ["stay"] * \
        sim.reading_ticks(long)


def test_a_question_needs_an_answer_and_answering_costs_typing():
    lay, view = start_view("easy")
    sim = SimHuman(lay, lay.seats.human, 0, {**QUIET, "trust": 1.0})
    sim.hear(RobotMessage(0, "suggestion", "Shall we do that?", awaiting=True))
    before = sim.lost_ticks
    said = sim.take_messages(replace(view, conversation_open=True))
    assert len(said) == 1 and sim.lost_ticks > before


def test_instructions_are_read_as_sentences():
    intent = read_instruction("Please put the onion in the pot at (3, 0).")
    assert intent is not None and intent.task_type == TaskType.PUTTING
    assert intent.item == "onion" and intent.cell == (3, 0)
    assert read_instruction("Please take the soup from the pot at (3, 0) with a dish.").item \
        == "soup"
    assert read_instruction("hello there") is None
    lay, view = start_view("easy")
    assert find_step(read_instruction("Please get an onion from the onion dispenser at "
                                      "(99, 99)."), view.graph, lay) is None


# ------------------------------------------------------------ mistakes --

def test_mistakes_grow_as_the_kitchen_outgrows_the_skill():
    easy, hard = load_layout("easy"), load_layout("hard")
    skilled = SimHuman(hard, 0, 0, {"skill": 0.9})
    assert skilled.p_mistake == pytest.approx(SLIP)
    weak_easy = SimHuman(easy, 0, 0, {"skill": 0.15})
    weak_hard = SimHuman(hard, 0, 0, {"skill": 0.15})
    assert SLIP < weak_easy.p_mistake < weak_hard.p_mistake


def at(view, tick: int, human: tuple[int, int], robot: tuple[int, int]):
    """The view at `tick` with the two chefs moved to these cells."""
    chefs = list(view.state.chefs)
    other = view.layout.seats.other(view.chef)
    chefs[view.chef] = chefs[view.chef]._replace(cell=human, held=None)
    chefs[other] = chefs[other]._replace(cell=robot)
    return replace(view, tick=tick, state=view.state._replace(chefs=tuple(chefs)))


def test_a_person_in_the_way_yields_once_the_robot_waits_on_them():
    lay, view = start_view("hard")
    sim = SimHuman(lay, lay.seats.human, 0, {**QUIET, "knowledge": 1.0, "skill": 1.0})
    corridor = (4, 1)  # the junction above the pot's dead end
    sim._errand = ("block", corridor, 100)
    blocking = [still_in_the_way(sim, at(view, t, corridor, (3, 1))) for t in range(8)]
    # they linger while the robot has only just stopped, then see it wait and move on
    first_free = blocking.index(False)
    assert 0 < first_free and not any(blocking[first_free:])
    assert first_free * sim.tick_s >= YIELD_SECONDS


def still_in_the_way(sim: SimHuman, view) -> bool:
    """One tick; True while the person is still on their errand of standing in the way."""
    sim.act(view)
    return sim._errand is not None and sim._errand[0] == "block"


def test_a_lost_person_walks_about_rather_than_standing():
    lay, view = start_view("hard")
    lost = SimHuman(lay, lay.seats.human, 2, {**QUIET, "knowledge": 0.0, "skill": 0.0})
    acts, looking = [], 0
    for t in range(60):
        acts.append(lost.act(replace(view, tick=t)))
        looking += lost._errand is not None and lost._errand[0] == "wander"
    assert lost.current is None and lost.idle_ticks > 0  # nothing they know to do
    assert looking > 20 and sum(a in ("up", "down", "left", "right") for a in acts) > 10
    at_ease = SimHuman(lay, lay.seats.human, 2, {**QUIET, "knowledge": 0.0, "skill": 1.0})
    for t in range(60):  # skill covers the kitchen: they wait out of the way instead
        at_ease.act(replace(view, tick=t))
        assert at_ease._errand is None


def test_still_share_is_counted_over_the_logs_half_second_steps():
    b = Behaviour()
    for tick, action in enumerate(["stay", "stay", "up", "stay", "stay", "interact",
                                   "stay", "stay"]):
        b.note(action, tick, 0.25)
    figures = b.figures()
    assert figures["still_share"] == pytest.approx(2 / 4)  # windows (0,1) and (6,7)
    assert figures["first_interact_s"] == pytest.approx(1.25)
    assert figures["interacts_per_minute"] == pytest.approx(1 / (8 * 0.25 / 60))


def test_pace_sets_how_often_a_key_is_pressed():
    lay, view = start_view("easy")

    def still(pace: float) -> int:
        sim = SimHuman(lay, lay.seats.human, 3, {**QUIET, "pace": pace, "knowledge": 1.0})
        return [sim.act(replace(view, tick=t)) for t in range(40)].count("stay")

    assert still(1.0) > still(0.25) + 10


# ----------------------------------------------------------------- talk --

def test_a_sim_offers_only_what_it_knows():
    lay, view = start_view("easy")
    sim = SimHuman(lay, lay.seats.human, 0, {"initiative": 30.0, "knowledge": 0.0})
    said = {sim.initiate(replace(view, tick=t)) for t in range(400)}
    needs = {p.text for p in PHRASINGS if p.needs}
    assert not needs & said


def test_the_model_never_sees_the_mode():
    """A mode renamed (same switches, other name) gives the very same trial."""
    from hrtml_plugins.feedback_modes.basic import SuperactiveMode

    class Renamed(SuperactiveMode):
        name = "not-a-mode-anyone-knows"

    def play(rename: bool) -> tuple[int, list[str]]:
        lay = load_layout("medium")
        sim = SimHuman(lay, lay.seats.human, 5, {"initiative": 1.0})
        session = Session(SessionConfig(layout="medium", mode="superactive", seed=5), sim,
                          pm=built_in_pm())
        if rename:
            session.mode = Renamed()
        return session.run().score, sim.said

    assert play(False) == play(True)


def test_when_a_sim_speaks_does_not_depend_on_when_the_chat_was_open():
    """Common random numbers: the chance of speaking is drawn every tick, chat or not, so
    a mode that opens the chat a few ticks late meets a person who speaks up on the same
    ticks afterwards (what they say may differ: they do not repeat themselves)."""
    lay, view = start_view("easy")

    def speaking_ticks(closed_ticks: int) -> list[int]:
        sim = SimHuman(lay, lay.seats.human, 5, {"initiative": 8.0})
        ticks = []
        for t in range(240):
            if sim.take_messages(replace(view, tick=t, can_chat=t >= closed_ticks)):
                ticks.append(t)
            sim.busy = 0  # only the talk is compared here
        return [t for t in ticks if 40 <= t < 160]

    late = speaking_ticks(closed_ticks=40)
    assert len(late) >= 2 and late == speaking_ticks(closed_ticks=0)


def test_what_they_wanted_to_say_and_got_no_answer_to_costs_waiting():
    """With the chat closed, each urge to speak (one per cool-down) is typed and waited on
    for `unanswered` seconds; with the chat open the message is sent instead, and 0 is off."""
    lay, view = start_view("easy")

    def play(unanswered: float, can_chat: bool) -> SimHuman:
        sim = SimHuman(lay, lay.seats.human, 5, {"initiative": 8.0, "unanswered": unanswered})
        for t in range(240):
            sim.take_messages(replace(view, tick=t, can_chat=can_chat))
        return sim

    closed = play(4.0, can_chat=False)
    urges = closed.use.advice["unanswered"]
    assert urges >= 2
    assert closed.use.figures()["unanswered"] == urges
    typing_only = closed.busy - closed._waiting_left
    assert closed._waiting_left == urges * closed._ticks(4.0)
    assert typing_only == closed.lost_ticks  # the typing counts as reading/typing time
    off = play(0.0, can_chat=False)
    assert off.busy == 0 and off.use.advice["unanswered"] == 0
    spoken = play(4.0, can_chat=True)
    assert spoken.use.advice["unanswered"] == 0 and spoken._waiting_left == 0 and spoken.said
