"""Assignment with a slow backend costs no round trip the rules would not: the first
subtasks are asked before the clock starts (as the first graph is), a stale human's
subtask is offered to a free robot before asking (not one answer later), and only when
the robot could do it (an onion the human carries cannot be put in by the robot)."""

from __future__ import annotations

from helpers import Follower, built_in_pm
from test_ask_ahead import Slow
from test_manager import World

from hrtml_core.framework.manager import STALE_TICKS
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.framework.sink import MemorySink
from hrtml_core.graph import Status, TaskType


def _session(backend, human=None, sink=None, seconds: float = 10) -> Session:
    return Session(SessionConfig(layout="easy", mode="passive", seconds=seconds),
                   human or Follower("easy"), pm=built_in_pm(), backend=backend, sink=sink)


def test_a_slow_backend_gives_both_chefs_their_first_subtask_before_the_first_tick():
    session = _session(Slow(2.0))
    session.start()
    assert session.manager.assigned_to("robot") is not None
    assert session.manager.assigned_to("human") is not None
    assert session.state.timestep == 0


def test_the_first_assignment_is_stored_on_tick_zero_and_the_robot_moves_at_once():
    sink = MemorySink()
    session = _session(Slow(2.0), sink=sink)
    session.run()
    ticks = sink.trials[0].ticks
    assert [c.kind for c in ticks[0].calls][:2] == ["generate_graph", "assign"]
    assert ticks[0].robot_action != "stay"  # no 8 ticks (2 s) waiting for the answer


def test_an_inline_backend_is_asked_on_tick_zero_as_before():
    session = _session(None)  # rules: answers at once, in the loop
    session.start()
    assert session.manager.assigned_to("robot") is None
    session.tick()
    assert session.manager.assigned_to("robot") is not None


def _stale_human_on(world: World, task_type: TaskType, holding=None) -> int:
    """The human on the first ready subtask of `task_type`, not moved for a while; the
    robot free, with nothing else it could take."""
    node = next(n for n in world.graph.subtasks if n.task_type == task_type)
    for other in world.graph.subtasks:
        if other.id != node.id and other.status != Status.SUCCESS:
            world.graph.update(other.id, status=Status.SUCCESS)
    world.graph.update(node.id, status=Status.EXECUTING, assignee="human")
    world.manager._assigned["human"] = node.id
    world.manager._progress_tick["human"] = 0
    world.state = world.state._replace(timestep=STALE_TICKS + 1)
    if holding is not None:
        world.hold("human", holding)
    return node.id


def test_a_stale_humans_get_step_is_offered_to_the_free_robot_before_asking():
    world = World()
    sid = _stale_human_on(world, TaskType.GETTING)
    assert world.manager.release_stale_human(world.graph, world.situation())
    assert world.manager.assigned_to("human") is None
    assert world.graph.get(sid).assignee is None


def test_a_put_the_stale_human_carries_the_item_for_stays_theirs():
    world = World()
    sid = _stale_human_on(world, TaskType.PUTTING, holding="onion")
    assert world.graph.get(sid).item == "onion"
    assert not world.manager.robot_may_take_over(world.graph, world.situation())
    assert not world.manager.release_stale_human(world.graph, world.situation())
    assert world.manager.assigned_to("human") == sid


def test_a_human_still_moving_keeps_their_step():
    world = World()
    _stale_human_on(world, TaskType.GETTING)
    world.manager._progress_tick["human"] = world.state.timestep - 1
    assert not world.manager.release_stale_human(world.graph, world.situation())

