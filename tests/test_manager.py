"""The Manager's rules, one by one, with the rules backend behind it."""

from __future__ import annotations

import pytest
from hrtml_plugins.llm_backends.rules.backend import RulesBackend

from hrtml_core.framework.manager import Manager, overdue_limit
from hrtml_core.graph import (
    AddEmergency,
    SetNotes,
    SetParents,
    Status,
    Subtask,
    SubtaskGraph,
    TaskType,
)
from hrtml_core.graph.recipes import standard_subtasks
from hrtml_core.kitchen import Event, EventKind, Kitchen, load_layout
from hrtml_core.planning.costs import cost_table
from hrtml_core.reasoning.caller import Reasoner
from hrtml_core.reasoning.requests import AssignmentAnswer, RequestKind, Situation


class World:
    def __init__(self, name: str = "easy") -> None:
        self.layout = load_layout(name)
        self.kitchen = Kitchen(self.layout)
        self.state = self.kitchen.reset()
        self.costs = cost_table(self.layout)
        self.order = self.layout.orders[0]
        self.graph = SubtaskGraph(standard_subtasks(self.layout, self.order), self.layout,
                                  self.order, costs=self.costs)
        self.calls = []
        self.manager = Manager(Reasoner(RulesBackend()), robot=self.layout.robot,
                               record=self.calls.append)

    def situation(self) -> Situation:
        return Situation(layout=self.layout, state=self.state, costs=self.costs,
                         order=self.order, graph=self.graph, robot=self.layout.robot)

    def hold(self, role: str, item) -> None:
        idx = self.manager.index(role)
        chefs = list(self.state.chefs)
        chefs[idx] = chefs[idx]._replace(held=item)
        self.state = self.state._replace(chefs=tuple(chefs))

    def place(self, role: str, cell: tuple[int, int]) -> None:
        idx = self.manager.index(role)
        chefs = list(self.state.chefs)
        chefs[idx] = chefs[idx]._replace(cell=cell)
        self.state = self.state._replace(chefs=tuple(chefs))

    def assign(self):
        """One ASSIGN round as the Session runs it: prepare, ask, apply."""
        asked = self.manager.prepare(self.graph, self.situation())
        if asked is None:
            return None
        return self.manager.finish(self.graph, self.manager.reasoner.call(
            RequestKind.ASSIGN, asked), asked)

    def event(self, role: str, kind: EventKind, position: int, item: str | None):
        return Event(self.state.timestep, kind, self.manager.index(role), position, item)


def test_never_the_same_subtask_to_both():
    w = World()
    a = w.assign()
    assert a.robot is not None and a.human is not None and a.robot.id != a.human.id
    assert w.graph.get(a.robot.id).assignee == "robot"
    assert w.graph.get(a.human.id).assignee == "human"
    assert a.instruction.startswith("Please get an onion")
    assert w.calls and w.calls[0].kind == "assign" and not w.calls[0].fallback


def test_emergency_first():
    w = World()
    cell = w.layout.free_cells[-1]
    w.graph.apply(AddEmergency(subtask=Subtask(
        id=w.graph.next_id(), name="Move away", task_type=TaskType.MOVING, destination=cell,
        preferred="robot")))
    a = w.assign()
    assert a.robot.task_type == TaskType.MOVING and a.robot.status == Status.EMERGENCY
    assert a.human is not None and a.human.task_type == TaskType.GETTING


def test_robot_is_kept_busy_before_the_human():
    w = World()
    for s in w.graph.subtasks:  # leave a single ready subtask: start cooking
        if s.task_type in (TaskType.GETTING, TaskType.PUTTING) and s.item in ("onion",):
            w.graph.mark(s.id, Status.SUCCESS)
    ready = w.graph.ready()
    assert [s.name for s in ready] == ["Start cooking"]
    a = w.assign()
    assert a.robot is not None and a.robot.name == "Start cooking" and a.human is None


def test_priority_then_cost():
    w = World("hard")
    a = w.assign()
    ready_priorities = [s.priority for s in w.graph.subtasks if s.task_type == TaskType.GETTING
                        and s.item in ("onion", "tomato")]
    assert a.robot.priority == max(ready_priorities)
    # Among equal priorities, the robot takes the cheaper one for it.
    table = w.costs
    robot_cell = w.state.chefs[w.layout.robot].cell
    same = [s for s in w.graph.subtasks if s.priority == a.robot.priority
            and s.task_type == TaskType.GETTING]
    costs = [min(table.cell_cost(robot_cell, t) for t in s.targets) for s in same]
    assert min(table.cell_cost(robot_cell, t) for t in a.robot.targets) == min(costs)


def test_type_constraints_from_what_a_chef_holds():
    w = World()
    w.hold("robot", "onion")
    w.graph.mark(0, Status.SUCCESS)  # a get-onion is done, so its put is ready
    a = w.assign()
    assert a.robot.task_type == TaskType.PUTTING and a.robot.item == "onion"
    w2 = World()
    w2.hold("robot", "dish")
    assert w2.assign().robot is None  # nothing to do with a dish yet


def test_human_preferences_are_honoured():
    w = World()
    onion_gets = [s.id for s in w.graph.subtasks if s.name == "Get onion"]
    w.graph.apply(SetNotes(ids=onion_gets, notes="human prefers onions", preferred="human"))
    a = w.assign()
    assert a.human is not None and a.human.id in onion_gets
    assert a.robot is None or a.robot.id not in onion_gets


def prefer_onions(w: World) -> list[int]:
    ids = [s.id for s in w.graph.subtasks if s.name == "Get onion"]
    w.graph.apply(SetNotes(ids=ids, notes="human prefers onions", preferred="human"))
    return ids


def test_a_preference_is_left_to_a_free_human_near_the_step():
    w = World("hard")  # onions at the bottom of the left dead end
    onions = prefer_onions(w)
    w.place("robot", (1, 2))
    w.place("human", (1, 1))  # as near the onions as the robot, give or take a step
    a = w.assign()
    assert a.robot is not None and a.robot.id not in onions and a.robot.item == "tomato"
    assert a.human is not None and a.human.id in onions
    assert a.instruction.startswith("Please get an onion")


def test_a_free_human_far_from_the_step_does_not_hold_the_robot_up():
    w = World("hard")
    onions = prefer_onions(w)
    w.place("robot", (1, 2))  # two steps from the onions
    w.place("human", (7, 4))  # the far end of the tomato corridor
    a = w.assign()
    assert a.robot is not None and a.robot.id in onions  # the robot takes the near onion
    assert a.human is not None and a.human.id != a.robot.id


def test_a_busy_humans_preferred_step_is_the_robots_last_resort():
    w = World("hard")
    onions = prefer_onions(w)
    w.place("robot", (1, 2))
    w.place("human", (7, 4))
    tomato = next(s for s in w.graph.ready() if s.item == "tomato")
    w.manager.apply_assignment(w.graph, AssignmentAnswer(robot_subtask=None, human_subtask=tomato.id),
                               w.state, w.costs)
    a = w.assign()  # the human is on the tomato: the robot may take a preferred onion
    assert a.robot is not None and a.robot.id in onions


def test_the_robot_puts_what_it_holds_even_where_the_human_prefers_the_step():
    """Leaving a put it holds the item for, the robot would set the onion down, be given
    the put-aside onion's fetch, pick it up again and so on every other tick (seen in 9
    of 240 trials, for the rest of the trial): it does the step itself."""
    w = World()
    a = w.assign()
    onion = w.layout.positions_of("O")[0].id
    w.manager.observe(w.graph, [w.event("robot", EventKind.PICKED, onion, "onion")], w.state)
    w.hold("robot", "onion")
    put = next(s for s in w.graph.ready() if s.task_type == TaskType.PUTTING
               and s.item == "onion" and a.robot.id in s.parents)
    w.graph.apply(SetNotes(ids=[put.id], notes="human prefers onions", preferred="human"))
    w.manager.release(w.graph, "human")  # a free human, as near the pot as the robot
    w.place("human", w.state.chefs[w.manager.index("robot")].cell)
    assert set(w.manager.free()) == {"robot", "human"}
    assert w.assign().robot.id == put.id


def test_a_fetch_whose_item_would_wait_in_the_hands_comes_after_one_that_leads_on():
    w = World("hard")
    get_tomato = next(s for s in w.graph.subtasks if s.name == "Get tomato")
    put_tomato = next(s for s in w.graph.subtasks if s.name == "Put tomato in pot")
    put_onion = next(s for s in w.graph.subtasks if s.name == "Put onion in pot")
    w.graph.apply(SetParents(id=put_tomato.id, parents=[get_tomato.id, put_onion.id]))
    w.place("robot", (7, 4))  # at the tomatoes, the far end from the onions
    w.place("human", (7, 3))
    w.manager.apply_assignment(w.graph, AssignmentAnswer(
        robot_subtask=None, human_subtask=put_onion.parents[0]), w.state, w.costs)
    a = w.assign()
    assert a.robot is not None and a.robot.item == "onion"


def test_status_from_events_and_readiness():
    w = World()
    a = w.assign()
    onion = w.layout.positions_of("O")[0].id
    changes = w.manager.observe(w.graph, [w.event("robot", EventKind.PICKED, onion, "onion")],
                                w.state)
    assert w.graph.get(a.robot.id).status == Status.SUCCESS
    put = next(s for s in w.graph.subtasks if a.robot.id in s.parents)
    assert put.status == Status.READY_TO_EXECUTE
    assert any(c.subtask == put.id and c.new == "READY_TO_EXECUTE" for c in changes)
    assert w.manager.assigned_to("robot") is None


def test_human_doing_another_subtask_is_noticed():
    w = World()
    w.assign()
    suggested = w.manager.assigned_to("human")
    robot_task = w.manager.assigned_to("robot")
    other = next(s for s in w.graph.ready() if s.id not in (suggested, robot_task))
    # The human picks a dish?  No: it picks an onion, finishing another ready get-onion.
    onion = other.targets[0]
    changes = w.manager.observe(w.graph, [w.event("human", EventKind.PICKED, onion, "onion")],
                                w.state)
    done = [c for c in changes if c.new == "SUCCESS"]
    assert done and done[0].subtask in (other.id, suggested)
    if done[0].subtask == other.id:
        assert w.graph.get(suggested).status == Status.READY_TO_EXECUTE
        assert w.graph.get(suggested).assignee is None


def test_overdue_subtask_is_failed_and_reassigned():
    w = World()
    w.assign()
    sid = w.manager.assigned_to("robot")
    planned = w.manager.planned_cost("robot")
    for _ in range(overdue_limit(planned) + 1):
        changes = w.manager.observe(w.graph, [], w.state)
    # The change says what the subtask really became (back in the pool), and why.
    release = [c for c in changes if c.subtask == sid]
    assert release and release[0].note.startswith("failed: overdue")
    assert release[0].new == w.graph.get(sid).status.value == "READY_TO_EXECUTE"
    assert w.manager.assigned_to("robot") is None
    assert w.assign().robot is not None


def test_subtask_impossible_with_held_item_is_released():
    w = World()
    w.assign()
    sid = w.manager.assigned_to("robot")
    w.hold("robot", "dish")
    changes = w.manager.observe(w.graph, [], w.state)
    assert any(c.subtask == sid and "no longer possible" in c.note for c in changes)


@pytest.mark.parametrize("name", ["easy", "medium", "hard", "cramped_room"])
def test_judge_agrees_with_events(name):
    w = World(name)
    w.manager.use_judge = True
    w.assign()
    onion = w.layout.positions_of("O")[0].id
    ev = w.event("robot", EventKind.PICKED, onion, "onion")
    w.manager.observe(w.graph, [ev], w.state, w.situation())
    [judgement] = w.manager.judgements
    result = w.manager.reasoner.run(w.manager.reasoner.prepare(RequestKind.JUDGE,
                                                               judgement.situation))
    w.manager.compare(judgement, result)
    assert w.manager.disagreements == [] and w.calls[-1].kind == "judge_status"


def test_a_judge_that_disagrees_with_the_events_is_logged_not_followed():
    w = World()
    w.manager.use_judge = True
    w.assign()
    onion = w.layout.positions_of("O")[0].id
    w.manager.observe(w.graph, [w.event("robot", EventKind.PICKED, onion, "onion")], w.state,
                      w.situation())
    [judgement] = w.manager.judgements
    wrong = next(s.id for s in w.graph.subtasks if s.id not in judgement.by_events)
    result = w.manager.reasoner.run(w.manager.reasoner.prepare(RequestKind.JUDGE,
                                                               judgement.situation))
    result.answer = type(result.answer)(finished_subtask_ids=[wrong])
    statuses = [s.status for s in w.graph.subtasks]
    w.manager.compare(judgement, result)
    assert len(w.manager.disagreements) == 1 and f"judge says [{wrong}]" in \
        w.manager.disagreements[0]
    assert [s.status for s in w.graph.subtasks] == statuses  # the events decide


def test_a_released_emergency_reports_that_it_stays_urgent():
    w = World()
    cell = w.layout.free_cells[-1]
    w.graph.apply(AddEmergency(subtask=Subtask(
        id=w.graph.next_id(), name="Move out of the way", task_type=TaskType.MOVING,
        destination=list(cell))))
    w.assign()
    sid = w.manager.assigned_to("robot")
    assert w.graph.get(sid).status == Status.EMERGENCY
    [change] = w.manager.release(w.graph, "robot", "failed: test")
    assert change.new == "EMERGENCY" and change.note == "failed: test"


def test_did_another_subtask_note_lands_on_the_release_not_the_success():
    w = World()
    a = w.assign()
    mine = a.human.id
    other = next(s for s in w.graph.ready() if s.id not in (mine, a.robot.id)
                 and s.item == a.human.item) if any(
        s.item == a.human.item for s in w.graph.ready() if s.id not in (mine, a.robot.id)
    ) else None
    if other is None:
        pytest.skip("no second subtask of the same item on this layout")
    onion = min(other.targets)
    changes = w.manager.observe(w.graph, [w.event("human", EventKind.PICKED, onion,
                                                  other.item)], w.state)
    success = [c for c in changes if c.new == "SUCCESS"]
    assert success and all("instead" not in c.note for c in success)


def test_a_pot_started_for_a_request_settles_the_plans_start_of_that_pot():
    # "start the pot now": a temporary "Start cooking" beside the plan's own. Once the pot
    # cooks, the plan's step must be done too, or it is assigned on a cooking pot (where
    # interacting does nothing) for the rest of the trial.
    w = World()
    plan = next(s for s in w.graph.subtasks if s.task_type == TaskType.OPERATING)
    pot = plan.targets[0]
    w.graph.update(plan.id, targets=[pot])  # narrowed to the pot the onions went into
    temp = Subtask(id=w.graph.next_id(), name="Start cooking", task_type=TaskType.OPERATING,
                   targets=[pot])
    w.graph.apply(AddEmergency(subtask=temp))
    changes = w.manager.observe(w.graph, [w.event("robot", EventKind.STARTED_COOKING, pot,
                                                  "soup")], w.state)
    assert w.graph.get(temp.id).status == Status.SUCCESS
    assert w.graph.get(plan.id).status == Status.SUCCESS
    assert any(c.subtask == plan.id and c.new == "SUCCESS" and c.chef is None for c in changes)


def test_a_pot_started_early_leaves_out_the_ingredients_not_yet_in_it():
    # "start the pot now" with one onion in: the soup cooks without the other two, so
    # their puts (narrowed to that pot) and their gets must not be assigned any more
    # (a cooking pot takes nothing: a person carried an ingredient to it for 130 ticks).
    w = World()
    puts = [s for s in w.graph.subtasks if s.task_type == TaskType.PUTTING and s.item == "onion"]
    gets = {s.id for p in puts for s in (w.graph.get(i) for i in p.parents) if s.item == "onion"}
    pot = puts[0].targets[0]
    first = puts[0]
    w.graph.mark(next(iter(w.graph.get(i) for i in first.parents)).id, Status.SUCCESS)
    w.graph.update(first.id, status=Status.EXECUTING, assignee="robot")
    w.manager._assigned["robot"] = first.id
    w.hold("robot", "onion")
    w.manager.observe(w.graph, [w.event("robot", EventKind.ADDED_TO_POT, pot, "onion")],
                      w.state)
    assert w.graph.get(first.id).status == Status.SUCCESS
    left = [p for p in puts if p.id != first.id]
    assert all(tuple(w.graph.get(p.id).targets) == (pot,) for p in left)  # narrowed
    w.graph.update(left[0].id, status=Status.EXECUTING, assignee="human")  # on its way
    w.manager._assigned["human"] = left[0].id
    temp = Subtask(id=w.graph.next_id(), name="Start cooking", task_type=TaskType.OPERATING,
                   targets=[pot])
    w.graph.apply(AddEmergency(subtask=temp))
    changes = w.manager.observe(w.graph, [w.event("robot", EventKind.STARTED_COOKING, pot,
                                                  "soup")], w.state)
    for p in left:
        assert w.graph.get(p.id).status == Status.SUCCESS
        assert any(c.subtask == p.id and "left out" in c.note for c in changes)
    assert all(w.graph.get(g).status == Status.SUCCESS for g in gets)
    assert w.manager.assigned_to("human") is None  # free of a step nobody can do now
    assert all(s.status == Status.SUCCESS for s in w.graph.subtasks
               if s.task_type == TaskType.OPERATING)
