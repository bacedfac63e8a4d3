"""The rules backend's language understanding: a phrasing corpus and graph revisions.

The corpus (tests/data/phrasings.toml) is read on four layouts; every clear
phrasing's revisions must apply to the standard graph, every unclear one
must come with a question. The tests after it check what the revisions do.
"""

from __future__ import annotations

import random
import tomllib
from pathlib import Path

import pytest
from hrtml_plugins.llm_backends.rules.meaning import Intent
from hrtml_plugins.llm_backends.rules.normalize import correct_typo, normalize
from hrtml_plugins.llm_backends.rules.revise import revise, revise_message
from hrtml_plugins.llm_backends.rules.understand import classify, previous_unclear, understand

from hrtml_core.graph.graph import SubtaskGraph
from hrtml_core.graph.recipes import standard_subtasks
from hrtml_core.graph.revisions import AddEmergency, InsertHandoff, SetNotes, SetParents
from hrtml_core.graph.subtask import Status, TaskType
from hrtml_core.kitchen import Kitchen, KitchenState, Layout, Soup, load_layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.requests import Situation

LAYOUTS = ("easy", "medium", "hard", "cramped_room")
CORPUS = tomllib.loads(
    (Path(__file__).parent / "data" / "phrasings.toml").read_text(encoding="utf-8")
)["phrasing"]


def _layout(name: str) -> Layout:
    return load_layout(name)


def _graph(layout: Layout) -> SubtaskGraph:
    order = layout.orders[0]
    return SubtaskGraph(standard_subtasks(layout, order), layout, order)


def _situation(layout: Layout, message: str = "", state: KitchenState | None = None,
               graph: SubtaskGraph | None = None, **extra) -> Situation:
    return Situation(layout=layout, state=state or Kitchen(layout).reset(),
                     costs=cost_table(layout), order=layout.orders[0],
                     graph=graph or _graph(layout), robot=layout.robot, message=message,
                     **extra)


def _cases():
    for entry in CORPUS:
        for name in entry.get("layouts", LAYOUTS):
            label = entry["text"][:40] + (f" <- {entry['previous'][:20]}"
                                          if "previous" in entry else "")
            yield pytest.param(entry, name, id=f"{name}:{label}")


def test_corpus_is_big_and_covers_every_type():
    assert len(CORPUS) >= 60
    for qtype in (0, 1, 2, 3):
        assert sum(1 for e in CORPUS if e["type"] == qtype) >= 10


@pytest.mark.parametrize(("entry", "layout_name"), list(_cases()))
def test_phrasing(entry: dict, layout_name: str):
    layout = _layout(layout_name)
    state = Kitchen(layout).reset()
    u = understand(entry["text"], layout, state, layout.robot, previous=entry.get("previous"))
    assert u.query_type == entry["type"], (u.question, u.intent)
    if "intent" in entry:
        assert u.intent == Intent(entry["intent"])
    if entry["type"] == 0:
        assert u.question.strip()
        if "ask" in entry:
            assert entry["ask"].lower() in u.question.lower(), u.question
        return
    assert not u.question
    for item in entry.get("items", []):
        assert item in u.items, u.items
    for action in entry.get("actions", []):
        assert action in u.actions, u.actions
    if "who" in entry:
        got = {1: u.giver, 2: u.assignments[0].who if u.assignments else None,
               3: u.who}[entry["type"]]
        assert got == entry["who"]
    if "taker" in entry:
        assert u.taker == entry["taker"]
    if layout_name in entry.get("counter", {}):
        assert u.counter == entry["counter"][layout_name]
    if u.counter is not None:
        assert layout.positions[u.counter].tile.value == "X"
    if "cell" in entry:
        assert u.cell == tuple(entry["cell"])
    if u.cell is not None:
        assert layout.is_free(u.cell)

    # every clear phrasing revises the standard graph cleanly
    situation = _situation(layout, entry["text"])
    result = revise(u, situation)
    assert result.reply.strip()
    situation.graph.copy().apply(result.revisions)


# ------------------------------------------------------------- hand-offs --

@pytest.mark.parametrize("layout_name", LAYOUTS)
def test_handoff_reroutes_the_onions_through_the_counter(layout_name: str):
    layout = _layout(layout_name)
    situation = _situation(layout, "pass me the onions over counter 11")
    u = understand(situation.message, layout, situation.state, layout.robot)
    result = revise(u, situation)
    gets = [s for s in situation.graph.subtasks
            if s.task_type == TaskType.GETTING and s.item == "onion"]
    assert [r.after for r in result.revisions if isinstance(r, InsertHandoff)] == \
        [g.id for g in gets]
    graph = situation.graph.copy()
    before = len(graph)
    graph.apply(result.revisions)
    assert len(graph) == before + 2 * len(gets)
    for get in gets:
        put_on_counter = next(s for s in graph.subtasks if s.parents == [get.id]
                              and s.targets == [11])
        take = next(s for s in graph.subtasks if s.parents == [put_on_counter.id])
        assert take.task_type == TaskType.GETTING and take.targets == [11]
        assert take.preferred == "human" and graph.get(get.id).preferred == "robot"
        into_pot = [s for s in graph.subtasks if take.id in s.parents]
        assert into_pot and all(s.task_type == TaskType.PUTTING and s.item == "onion"
                                and get.id not in s.parents for s in into_pot)
        assert all(layout.positions[t].tile.value == "P" for s in into_pot for t in s.targets)


@pytest.mark.parametrize("layout_name", LAYOUTS)
def test_handoff_without_a_counter_picks_one_both_chefs_reach(layout_name: str):
    layout = _layout(layout_name)
    situation = _situation(layout, "put the onion there and I'll take it to the pot")
    result = revise_message(situation)
    handoffs = [r for r in result.revisions if isinstance(r, InsertHandoff)]
    assert handoffs
    counter = handoffs[0].counter
    table, state = situation.costs, situation.state
    assert layout.positions[counter].tile.value == "X"
    assert all(table.cell_cost(chef.cell, counter) is not None for chef in state.chefs)
    assert {h.counter for h in handoffs} == {counter}
    assert f"counter {counter}" in result.reply


def test_handoff_of_dishes_makes_plating_wait_for_the_counter():
    layout = _layout("easy")
    situation = _situation(layout, "pass me dishes over counter 16")
    result = revise_message(situation)
    graph = situation.graph.copy()
    graph.apply(result.revisions)
    take = next(s for s in graph.subtasks if s.name == "Get dish from counter 16")
    plate = next(s for s in graph.subtasks if s.item == "soup"
                 and s.task_type == TaskType.GETTING)
    assert take.id in plate.parents
    assert plate.preferred == "human"


def test_handoff_names_who_cannot_reach_the_counter():
    layout = _layout("easy")
    u = understand("pass me the onions over counter 7", layout, Kitchen(layout).reset())
    assert u.query_type == 0
    assert "both of us" in u.question and "Which counter" in u.question


# ----------------------------------------------------------- preferences --

@pytest.mark.parametrize("layout_name", LAYOUTS)
def test_preference_sets_preferred_on_the_matching_nodes(layout_name: str):
    layout = _layout(layout_name)
    situation = _situation(layout, "I'll get the onions and you do the dishes")
    result = revise_message(situation)
    assert all(isinstance(r, SetNotes) for r in result.revisions)
    graph = situation.graph.copy()
    graph.apply(result.revisions)
    for s in graph.subtasks:
        if s.task_type == TaskType.GETTING and s.item == "onion":
            assert s.preferred == "human" and "onion" in s.notes
        elif s.item == "dish" or (s.task_type == TaskType.GETTING and s.item == "soup"):
            assert s.preferred == "robot"
        else:
            assert s.preferred is None, s.name


def test_preference_skips_finished_subtasks():
    layout = _layout("easy")
    graph = _graph(layout)
    graph.mark(0, Status.SUCCESS)
    situation = _situation(layout, "let me do the onions", graph=graph)
    result = revise_message(situation)
    ids = {i for r in result.revisions for i in r.ids}
    assert 0 not in ids and {1, 2, 3, 4, 5} <= ids


def test_preference_for_the_rest_takes_what_is_left():
    layout = _layout("easy")
    situation = _situation(layout, "I'll get onions and you do the rest")
    graph = situation.graph.copy()
    graph.apply(revise_message(situation).revisions)
    human = {s.id for s in graph.subtasks if s.preferred == "human"}
    robot = {s.id for s in graph.subtasks if s.preferred == "robot"}
    assert human == {0, 2, 4} and robot == {1, 3, 5, 6, 7, 8, 9}


def test_negated_preference_goes_to_the_other_chef():
    layout = _layout("easy")
    u = understand("I really hate serving", layout)
    assert u.query_type == 2 and u.assignments[0].who == "robot"


# ------------------------------------------------------------- temporary --

@pytest.mark.parametrize("layout_name", LAYOUTS)
@pytest.mark.parametrize("message", ["get out of the way", "move", "go to (3, 1)"])
def test_move_adds_an_emergency_moving_node_for_the_robot(layout_name: str, message: str):
    layout = _layout(layout_name)
    situation = _situation(layout, message)
    result = revise_message(situation)
    [add] = [r for r in result.revisions if isinstance(r, AddEmergency)]
    graph = situation.graph.copy()
    graph.apply(result.revisions)
    node = graph.get(add.subtask.id)
    assert node.status == Status.EMERGENCY and node.task_type == TaskType.MOVING
    assert node.preferred == "robot"
    assert layout.is_free(node.destination)
    assert node.destination != situation.state.chefs[layout.robot].cell
    assert graph.ready()[0].id == node.id


def test_make_way_leaves_the_humans_path_to_its_subtask():
    layout = _layout("easy")
    state = Kitchen(layout).reset()
    graph = _graph(layout)
    # the human heads for the right onion dispenser (6, 2); the robot stands on the way
    robot_cell, human_cell = (5, 2), (3, 2)
    chefs = (state.chefs[0]._replace(cell=robot_cell), state.chefs[1]._replace(cell=human_cell))
    state = state._replace(chefs=chefs)
    situation = _situation(layout, "out of my way please", state=state, graph=graph,
                           assigned={"human": 0})
    graph.update(0, targets=[14])
    result = revise_message(situation)
    cell = result.revisions[0].subtask.destination
    table = situation.costs
    goal = (5, 2)  # the only cell from which the human reaches (6, 2)
    assert cell not in (robot_cell, human_cell, goal)
    assert table.distance(human_cell, cell) + table.distance(cell, goal) > \
        table.distance(human_cell, goal)


def test_bring_me_a_dish_chains_two_emergencies():
    layout = _layout("easy")
    situation = _situation(layout, "bring me a dish")
    result = revise_message(situation)
    adds = [r for r in result.revisions if isinstance(r, AddEmergency)]
    assert [a.subtask.task_type for a in adds] == [TaskType.GETTING, TaskType.PUTTING]
    assert [r for r in result.revisions if isinstance(r, SetParents)] == \
        [SetParents(id=adds[1].subtask.id, parents=[adds[0].subtask.id])]
    graph = situation.graph.copy()
    graph.apply(result.revisions)
    put = graph.get(adds[1].subtask.id)
    assert put.parents == [adds[0].subtask.id] and put.status == Status.EMERGENCY
    counter = put.targets[0]
    assert layout.positions[counter].tile.value == "X"
    human = situation.state.chefs[layout.human].cell
    reach = [situation.costs.cell_cost(human, p.id) for p in layout.positions
             if p.tile.value == "X" and all(situation.costs.cell_cost(c.cell, p.id) is not None
                                            for c in situation.state.chefs)]
    assert situation.costs.cell_cost(human, counter) == min(reach)


def _with_onions_in_pot(layout: Layout, pot: int, n: int = 2) -> KitchenState:
    state = Kitchen(layout).reset()
    objects = dict(state.objects)
    objects[layout.positions[pot].cell] = Soup(("onion",) * n)
    return state._replace(objects=objects)


def test_start_the_pot_operates_the_pot_with_ingredients():
    layout = _layout("easy")
    state = _with_onions_in_pot(layout, 24)
    situation = _situation(layout, "start the pot now", state=state)
    result = revise_message(situation)
    [add] = result.revisions
    assert add.subtask.task_type == TaskType.OPERATING and add.subtask.targets == [24]
    situation.graph.copy().apply(result.revisions)


def test_start_an_empty_pot_changes_nothing_and_says_why():
    layout = _layout("easy")
    result = revise_message(_situation(layout, "cook now"))
    assert result.revisions == [] and "empty" in result.reply


def test_put_an_onion_in_the_pot_gets_then_puts():
    layout = _layout("easy")
    state = _with_onions_in_pot(layout, 3, 1)
    result = revise_message(_situation(layout, "put an onion in the pot now", state=state))
    adds = [r.subtask for r in result.revisions if isinstance(r, AddEmergency)]
    assert [(s.task_type, s.item) for s in adds] == [(TaskType.GETTING, "onion"),
                                                     (TaskType.PUTTING, "onion")]
    assert adds[1].targets == [3]  # the pot that already has an onion


def test_the_left_pot_is_the_one_on_the_left():
    layout = _layout("easy")  # pots at (3, 0) and (3, 5): top and bottom
    u = understand("put an onion in the bottom pot now", layout)
    assert u.targets == [24]
    u = understand("put an onion in the top pot now", layout)
    assert u.targets == [3]


def test_robot_holding_something_puts_it_down_first():
    layout = _layout("easy")
    state = Kitchen(layout).reset()
    robot = state.chefs[layout.robot]._replace(held="onion")
    chefs = tuple(robot if i == layout.robot else c for i, c in enumerate(state.chefs))
    state = state._replace(chefs=chefs)
    result = revise_message(_situation(layout, "bring me a dish", state=state))
    adds = [r.subtask for r in result.revisions if isinstance(r, AddEmergency)]
    assert [(s.task_type, s.item) for s in adds] == [
        (TaskType.PUTTING, "onion"), (TaskType.GETTING, "dish"), (TaskType.PUTTING, "dish")]


# ----------------------------------------------------- unclear and answers --

@pytest.mark.parametrize("message", ["", "   ", "hello!", "banana", "you do it"])
def test_unclear_messages_get_a_question(message: str):
    layout = _layout("easy")
    situation = _situation(layout, message)
    c = classify(message, situation)
    assert c.query_type == 0 and c.question.strip()
    result = revise_message(situation)
    assert result.revisions == [] and result.reply == c.question


def test_generic_question_offers_both_kinds_of_request():
    layout = _layout("easy")
    u = understand("banana", layout)
    assert u.question == ("Do you want me to change who does what, or should I do something "
                          "right now?")


def test_answer_to_the_question_comes_from_the_history():
    layout = _layout("easy")
    history = ["human: the dishes", "robot: Who should take care of the dishes: you or me?"]
    situation = _situation(layout, "me", history=history)
    assert classify("me", situation).query_type == 2
    result = revise_message(situation)
    graph = situation.graph.copy()
    graph.apply(result.revisions)
    assert graph.get(7).preferred == "human"


def test_previous_unclear_reads_plain_and_prefixed_history():
    assert previous_unclear(["onions", "Do you mean...?"]) == "onions"
    assert previous_unclear(["human: onions", "robot: Which?", "human: 2"], "2") == "onions"
    assert previous_unclear(["robot: Hi!"]) is None
    assert previous_unclear(["human: a", "robot: Okay."]) is None


def test_a_forced_type_reads_the_message_as_that_type():
    layout = _layout("easy")
    u = understand("counter 11 for the onions", layout, query_type=1)
    assert u.query_type == 1 and u.counter == 11 and u.items == ["onion"]


def test_a_quantity_chains_that_many_get_and_put_rounds():
    layout = _layout("easy")
    result = revise_message(_situation(layout, "put 2 onions in the pot"))
    adds = [r.subtask for r in result.revisions if isinstance(r, AddEmergency)]
    assert [(s.task_type, s.item) for s in adds] == [(TaskType.GETTING, "onion"),
                                                     (TaskType.PUTTING, "onion")] * 2
    links = [(r.id, r.parents) for r in result.revisions if isinstance(r, SetParents)]
    assert links == [(adds[k + 1].id, [adds[k].id]) for k in range(3)]


def test_bring_two_uses_two_counters_near_the_human():
    layout = _layout("easy")
    result = revise_message(_situation(layout, "bring me two onions"))
    puts = [r.subtask for r in result.revisions
            if isinstance(r, AddEmergency) and r.subtask.task_type == TaskType.PUTTING]
    assert len(puts) == 2 and puts[0].targets != puts[1].targets
    assert all(layout.positions[p.targets[0]].tile.value == "X" for p in puts)


def test_two_items_over_two_counters_pair_up_in_order():
    layout = _layout("medium")  # (5, 2) and (6, 2) are counters 16 and 17
    message = ("I would like to handle picking up onions and dishes as well as putting them "
               "on the counter (5, 2) and (6, 2)")
    u = understand(message, layout)
    assert u.query_type == 1 and u.giver == "human" and u.counters == [16, 17]
    result = revise(u, _situation(layout, message))
    assert {r.counter for r in result.revisions if isinstance(r, InsertHandoff)} == {16}
    assert any(getattr(r, "subtask", None) is not None and r.subtask.targets == [17]
               for r in result.revisions)


def test_a_named_direction_beats_a_plain_make_way():
    layout = _layout("easy")  # the robot starts at (2, 3); (3, 3) is free
    u = understand("you're in my way, go right", layout)
    assert u.intent == Intent.MOVE and u.cell == (3, 3)
    u = understand("you're in my way, go left", layout)  # (1, 3) is a counter
    assert u.intent == Intent.MAKE_WAY


_VOCABULARY = ("i you me we the a an now always counter pot left right top next to near between us "
          "here there ( ) , 3 1 7 11 99 # and but please not don't I'll you're let's out of my "
          "way aside onoin conter move go (3,1) 5,2 rest everything serving window for via over "
          "onion onions tomato dish dishes plate soup get put pass hand bring cook start serve "
          "deliver grab drop handle do fill wait ? ! .")
_WORDS = _VOCABULARY.split()


@pytest.mark.parametrize("layout_name", [*LAYOUTS, "forced_coordination", "counter_circuit"])
def test_random_messages_never_break_the_graph(layout_name: str):
    layout = _layout(layout_name)
    rng = random.Random(layout_name)
    base = Kitchen(layout).reset()
    pot = next(p for p in layout.positions if p.tile.value == "P")
    busy = base._replace(objects={pot.cell: Soup(("onion",) * 3, 4, 20)})
    for _ in range(150):
        message = " ".join(rng.choice(_WORDS) for _ in range(rng.randint(1, 10)))
        state = rng.choice([base, busy])
        situation = _situation(layout, message, state=state)
        u = understand(message, layout, state, layout.robot,
                       previous=rng.choice([None, "onions", "pass me onions"]))
        assert (u.query_type == 0) == bool(u.question)
        result = revise(u, situation)
        assert result.reply.strip()
        assert not result.reply.startswith("Sorry, I couldn't"), (message, result.reply)
        situation.graph.copy().apply(result.revisions)


# ---------------------------------------------------------- normalization --

@pytest.mark.parametrize(("typo", "word"), [("onoin", "onion"), ("oinons", "onions"),
                                             ("conter", "counter"), ("tomatos", "tomatos"),
                                             ("dihses", "dishes"), ("serv", "serve"),
                                             ("place", "place"), ("more", "more"),
                                             ("plats", "plates")])
def test_typos_of_key_words_are_fixed_and_others_left(typo: str, word: str):
    assert correct_typo(typo) == word


def test_normalize_expands_chat_shorthand():
    assert normalize("Ill grab the onoins, u get plates pls") == \
        "i will grab the onions , you get plates please"
    assert normalize("I'm gonna do dishes") == "i will do dishes"


def test_coordinates_name_a_position_or_a_floor_cell():
    layout = _layout("easy")
    assert understand("pass onions over (5, 1)", layout).counter == 11
    assert understand("go to 4,2", layout).cell == (4, 2)
    u = understand("go to (3, 0)", layout)  # the pot: stand next to it
    assert u.cell == (3, 1) and u.query_type == 3
