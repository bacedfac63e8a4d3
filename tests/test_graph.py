"""The subtask graph: validation with reasons, readiness, priorities and every revision."""

from __future__ import annotations

import pytest

from hrtml_core.graph import (
    AddEmergency,
    AddSubtask,
    GraphError,
    InsertHandoff,
    RemoveSubtask,
    SetNotes,
    SetParents,
    Status,
    Subtask,
    SubtaskGraph,
    TaskType,
    standard_subtasks,
    validate,
)
from hrtml_core.kitchen import load_layout
from hrtml_core.planning.costs import cost_table


@pytest.fixture(params=["easy", "medium", "hard", "cramped_room", "counter_circuit"])
def layout(request):
    return load_layout(request.param)


def graph_for(layout):
    order = layout.orders[0]
    return SubtaskGraph(standard_subtasks(layout, order), layout, order, costs=cost_table(layout))


def counter(layout, n=0):
    return [p.id for p in layout.positions if p.tile.value == "X"][n]


def test_standard_graph_is_valid_for_every_order(layout):
    for order in layout.orders:
        subtasks = standard_subtasks(layout, order)
        assert validate(subtasks, layout, order) == []
        g = SubtaskGraph(subtasks, layout, order)
        ready = g.ready()
        assert ready and all(s.task_type == TaskType.GETTING for s in ready)
        assert len([s for s in subtasks if s.task_type == TaskType.PUTTING
                    and s.item != "soup"]) == len(order.ingredients)


def test_validation_reasons():
    lay = load_layout("easy")
    order = lay.orders[0]
    good = standard_subtasks(lay, order)
    dup = good + [good[0].model_copy()]
    assert any("duplicate subtask ids" in r for r in validate(dup, lay, order))
    bad_parent = [s.model_copy(update={"parents": [99]}) if s.id == 1 else s for s in good]
    assert any("unknown parents [99]" in r for r in validate(bad_parent, lay, order))
    wrong_tile = [s.model_copy(update={"targets": [counter(lay)]}) if s.id == 0 else s
                  for s in good]
    assert validate(wrong_tile, lay, order) == []  # a counter is fine for getting an onion
    serve_id = max(s.id for s in good)
    wrong_tile = [s.model_copy(update={"targets": [lay.positions_of("O")[0].id]})
                  if s.id == serve_id else s for s in good]
    reasons = validate(wrong_tile, lay, order)
    assert any("onion dispenser; expected a counter or serving window" in r for r in reasons)
    unknown_pos = [s.model_copy(update={"targets": [999]}) if s.id == 0 else s for s in good]
    assert any("unknown position 999" in r for r in validate(unknown_pos, lay, order))
    missing_onion = [s for s in good if s.id not in (0, 1)]
    missing_onion = [s.model_copy(update={"parents": [p for p in s.parents if p != 1]})
                     for s in missing_onion]
    assert any("does not cover the recipe" in r for r in validate(missing_onion, lay, order))
    no_serve = [s for s in good if s.id != serve_id]
    assert any("no subtask serves the soup" in r for r in validate(no_serve, lay, order))


def test_refused_revision_leaves_graph_unchanged():
    lay = load_layout("easy")
    g = graph_for(lay)
    before = g.to_json()
    last = max(s.id for s in g.subtasks)
    with pytest.raises(GraphError, match="cycle"):
        g.apply(SetParents(id=0, parents=[last]))
    with pytest.raises(GraphError, match="does not cover the recipe"):
        g.apply(RemoveSubtask(id=1))  # would leave two onions instead of three
    with pytest.raises(GraphError, match="not a counter"):
        g.apply(InsertHandoff(after=0, counter=lay.positions_of("P")[0].id))
    with pytest.raises(GraphError, match="no subtask 42"):
        g.apply(SetNotes(ids=[42], notes="x"))
    assert g.to_json() == before


def test_ready_set_follows_parents():
    lay = load_layout("cramped_room")
    g = graph_for(lay)
    assert [s.id for s in g.ready()] == [0, 2, 4]
    assert g.get(1).status == Status.NOT_READY
    changes = g.mark(0, Status.SUCCESS)
    assert (1, Status.NOT_READY, Status.READY_TO_EXECUTE) in changes
    for i in (1, 2, 3, 4, 5):
        g.mark(i, Status.SUCCESS)
    assert [s.name for s in g.ready()] == ["Start cooking"]
    assert not g.done


def test_priorities_are_accumulated_cost_to_sink():
    lay = load_layout("medium")
    g = graph_for(lay)
    table = cost_table(lay)
    serve = max(s.id for s in g.subtasks)
    assert g.get(serve).priority == 0
    plate = g.get(serve).parents[0]
    assert g.get(plate).priority == g.edge_cost(plate, serve, table)
    # A get-ingredient node is further from the end than its put.
    assert g.get(0).priority > g.get(1).priority > 0


def test_handoff_inserts_put_and_take_through_counter(layout):
    g = graph_for(layout)
    c = counter(layout, 3)
    notes = g.apply(InsertHandoff(after=0, counter=c, giver="robot", taker="human"))
    assert "hand-off" in notes[0]
    put, take = g.subtasks[-2], g.subtasks[-1]
    assert put.targets == [c] and put.task_type == TaskType.PUTTING and put.parents == [0]
    assert take.targets == [c] and take.task_type == TaskType.GETTING
    assert g.get(1).parents == [take.id]
    assert g.get(1).preferred == "human" and g.get(0).preferred == "robot"


def test_add_and_remove_nodes():
    lay = load_layout("easy")
    g = graph_for(lay)
    nid = g.next_id()
    extra = Subtask(id=nid, name="Wipe counter", task_type=TaskType.GETTING, item="dish",
                    targets=[lay.positions_of("D")[0].id])
    g.apply(AddSubtask(subtask=extra, children=[1]))
    assert nid in g.get(1).parents and g.get(1).status == Status.NOT_READY
    g.apply(RemoveSubtask(id=nid))
    assert nid not in g and g.get(1).parents == [0]


def test_removing_the_fetch_of_an_ingredient_is_refused(layout):
    """A put whose get was removed would wait for ever for a chef holding the item (the
    robot was assigned nothing it could do, 137 times in one trial): refused, unchanged."""
    g = graph_for(layout)
    fetch = next(s for s in g.subtasks if s.task_type == TaskType.GETTING
                 and s.item in layout.orders[0].ingredients)
    before = [s.model_dump() for s in g.subtasks]
    with pytest.raises(GraphError, match="does not cover the recipe"):
        g.apply(RemoveSubtask(id=fetch.id))
    assert [s.model_dump() for s in g.subtasks] == before


def test_notes_and_emergency():
    lay = load_layout("easy")
    g = graph_for(lay)
    g.apply(SetNotes(ids=[0, 2, 4], notes="human prefers to get onions", preferred="human"))
    assert all(g.get(i).preferred == "human" for i in (0, 2, 4))
    cell = lay.free_cells[0]
    move = Subtask(id=g.next_id(), name="Move out of the way", task_type=TaskType.MOVING,
                   destination=cell, assignee="robot")
    g.apply(AddEmergency(subtask=move))
    assert g.ready()[0].status == Status.EMERGENCY and g.ready()[0].destination == cell
    with pytest.raises(GraphError, match="not a floor cell"):
        g.apply(AddEmergency(subtask=move.model_copy(update={"id": g.next_id(),
                                                                "destination": (0, 0)})))


def test_text_and_json_rendering():
    lay = load_layout("hard")
    g = graph_for(lay)
    text = g.to_text()
    assert "Get tomato" in text and "edges (cost)" in text
    data = g.to_json()
    assert len(data["nodes"]) == len(g) and all(e["cost"] is not None for e in data["edges"])


def test_subtask_schema_is_json_schema():
    schema = Subtask.model_json_schema()
    assert {"id", "name", "task_type", "targets", "status", "notes", "parents"} <= set(
        schema["properties"])


def test_copy_shares_the_layout_and_cost_table_but_not_the_nodes():
    from hrtml_core.planning.costs import cost_table

    layout = load_layout("hard")
    order = layout.orders[0]
    costs = cost_table(layout)
    graph = SubtaskGraph(standard_subtasks(layout, order), layout, order, costs=costs)
    twin = graph.copy()
    assert twin.layout is graph.layout and twin.costs is graph.costs
    first = twin.subtasks[0]
    twin.update(first.id, notes="changed in the copy")
    assert graph.get(first.id).notes != "changed in the copy"
    assert twin.to_json() != graph.to_json()
