"""Revising for query type 3, errands: temporary subtasks for the robot, right now.

`AddEmergency` nodes for the robot. A chain ("bring me a dish" = get a dish,
then put it on a counter) is several emergencies linked by `SetParents`,
because `AddEmergency` always clears the parents.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import pairwise

from hrtml_plugins.llm_backends.rules.lexicon import ARTICLE, PLURAL
from hrtml_plugins.llm_backends.rules.meaning import Understanding
from hrtml_plugins.llm_backends.rules.work import Work, counter_near, ids

from hrtml_core.graph.revisions import AddEmergency, SetParents
from hrtml_core.graph.subtask import Subtask, TaskType
from hrtml_core.kitchen.layout import Cell
from hrtml_core.kitchen.usable import pot_can_start, pot_takes


def emergency(w: Work, name: str, task_type: TaskType, item: str | None = None,
              targets: list[int] | None = None, destination: Cell | None = None,
              note: str = "") -> int:
    """Add one temporary subtask for the robot, after the previous one of this answer."""
    nid = w.take_id()
    if task_type == TaskType.GETTING:
        w.holding = item
    elif task_type == TaskType.PUTTING:
        w.holding = None
    w.revisions.append(AddEmergency(subtask=Subtask(
        id=nid, name=name[:80], task_type=task_type, item=item, targets=targets or [],
        destination=destination, preferred="robot", soup=w.graph.soup,
        notes=(note or "the robot does this now, as the human asked")[:200])))
    return nid


def chain(w: Work, ids: list[int]) -> None:
    """Make each temporary subtask wait for the one before (AddEmergency clears parents)."""
    for before, after in pairwise(ids):
        w.revisions.append(SetParents(id=after, parents=[before]))


def _drop_first(w: Work, keep: str | None = None) -> list[int]:
    """If the robot holds something it must not carry into the task, put it down first."""
    held = w.holding
    if held is None or held == keep:
        return []
    counter = counter_near(w, "robot")
    if counter is None:
        counter = _robot_counter(w)
    if counter is None:
        return []
    nid = emergency(w, f"Put {held} on counter {counter}", TaskType.PUTTING, item=held,
                    targets=[counter], note="the robot frees its hands first")
    return [nid]


def _robot_counter(w: Work, exclude: Iterable[int] = ()) -> int | None:
    skip = set(exclude)
    options = [p for p in ids(w.layout.counters) if p not in skip and not w.occupied(p)
               and w.reach("robot", p) is not None]
    return min(options, key=lambda p: (w.reach("robot", p), p)) if options else None


def _sources(item: str, w: Work, exclude: Iterable[int] = ()) -> list[int]:
    """Where the robot can get the item: its dispensers and counters it lies on."""
    dispensers = w.layout.dispensers(item) if item in ("onion", "tomato", "dish") else ()
    skip = set(exclude)
    found = [p for p in ids(dispensers) if p not in skip] + \
        [p for p in w.counters_holding(item) if p not in skip]
    reachable = [p for p in found if w.reach("robot", p) is not None]
    return reachable or found


def _get_steps(item: str, w: Work, exclude: Iterable[int] = ()) -> list[int] | None:
    """Emergency steps that leave the robot holding the item (None if it cannot)."""
    held = w.holding
    if held == item:
        return []
    steps = _drop_first(w)
    if item == "soup":
        ready = [pid for pid, soup in w.pots() if soup is not None and not soup.is_idle]
        if not ready:
            return None
        if held != "dish" or steps:
            steps.append(emergency(w, "Get dish", TaskType.GETTING, item="dish",
                                   targets=_sources("dish", w)))
        steps.append(emergency(w, "Get soup from pot", TaskType.GETTING, item="soup",
                               targets=ready))
        return steps
    sources = _sources(item, w, exclude)
    if not sources:
        return None
    steps.append(emergency(w, f"Get {item}", TaskType.GETTING, item=item, targets=sources))
    return steps


def bring(u: Understanding, w: Work) -> str:
    """Get the item and leave it on a counter: the one named, else the nearest to the human.

    "bring me two onions" makes two rounds, onto two counters near the human.
    """
    item = u.items[0]
    times = 1 if u.counter is not None else max(1, min(u.count or 1, 3))
    counters: list[int] = []
    steps: list[int] = []
    for _ in range(times):
        counter = u.counter if u.counter is not None else counter_near(w, "human", counters)
        if counter is None:
            break
        got = _get_steps(item, w, exclude=[counter, *counters])
        if got is None:
            return ("There is no soup cooking yet, so I can't bring you one." if item == "soup"
                    else f"I can't get {ARTICLE[item]} right now.")
        steps += got
        steps.append(emergency(w, f"Put {item} on counter {counter}", TaskType.PUTTING,
                               item=item, targets=[counter],
                               note=f"the robot brings the human {ARTICLE[item]}"))
        counters.append(counter)
    if not counters:
        return "I found no counter we can both reach to leave it on."
    chain(w, steps)
    where = " and ".join(f"counter {c} {w.cell_text(c)}" for c in counters)
    what = ARTICLE[item] if len(counters) == 1 else f"{len(counters)} {PLURAL[item]}"
    if u.near_human or u.counter is None:
        return f"On it: I'll bring you {what} on {where}."
    return f"On it: I'll put {what} on {where}."


def fetch(u: Understanding, w: Work) -> str:
    item = u.items[0]
    if w.holding == item:
        return f"I'm already holding {ARTICLE[item]}."
    steps = _get_steps(item, w)
    if not steps:
        return f"I can't get {ARTICLE[item]} right now."
    chain(w, steps)
    return f"On it: I'll grab {ARTICLE[item]}."


def _open_pots(w: Work, named: list[int]) -> list[int]:
    """Pots that can take another ingredient, the ones already started on first."""
    capacity = w.layout.rules.pot_capacity
    pots = [(pid, soup) for pid, soup in w.pots() if not named or pid in named]
    usable = [(pid, soup) for pid, soup in pots if pot_takes(soup, capacity)]
    started = [pid for pid, soup in usable if soup is not None and soup.ingredients]
    return started or [pid for pid, _ in usable]


def fill_pot(u: Understanding, w: Work) -> str:
    """Get-and-put as many times as asked ("fill the pot": as many as still fit)."""
    item = u.items[0]
    pots = _open_pots(w, u.targets)
    if not pots:
        return "The pot is full or cooking already, so there is no room for more."
    room = min(w.layout.rules.pot_capacity - len(soup.ingredients if soup else ())
               for pid, soup in w.pots() if pid in pots)
    times = max(1, min(room, 3 if u.count is None else u.count))
    steps: list[int] = []
    for n in range(times):
        got = _get_steps(item, w)
        if got is None:
            return f"I can't get {ARTICLE[item]} right now."
        steps += got
        steps.append(emergency(w, f"Put {item} in pot", TaskType.PUTTING, item=item,
                               targets=pots, note=f"the robot adds {ARTICLE[item]} to the "
                               "pot"))
    chain(w, steps)
    which = f"pot {pots[0]}" if len(pots) == 1 else "the pot"
    what = ARTICLE[item] if times == 1 else f"{times} {PLURAL[item]}"
    return f"On it: {what} into {which}."


def cook(u: Understanding, w: Work) -> str:
    pots = [(pid, soup) for pid, soup in w.pots() if not u.targets or pid in u.targets]
    ready = [pid for pid, soup in pots if pot_can_start(soup)]
    if not ready:
        if any(soup is not None and not soup.is_idle for _, soup in pots):
            return "The pot is already cooking."
        return ("The pot is empty, so there is nothing to start yet; it gets started once "
                "the ingredients are in.")
    steps = _drop_first(w)
    steps.append(emergency(w, "Start cooking", TaskType.OPERATING, targets=ready,
                           note="the robot starts the pot now, as the human asked"))
    chain(w, steps)
    return f"Okay, starting pot {ready[0]} now." if len(ready) == 1 else \
        "Okay, starting the pot now."


def serve(u: Understanding, w: Work) -> str:
    windows = ids(w.layout.serving)
    if w.holding != "soup":
        steps = _get_steps("soup", w)
        if steps is None:
            return "There is no soup cooking yet, so there is nothing to serve."
    else:
        steps = []
    steps.append(emergency(w, "Serve soup", TaskType.PUTTING, item="soup", targets=windows,
                           note="the robot serves the soup now, as the human asked"))
    chain(w, steps)
    return "On it: I'll serve the soup."


def drop(u: Understanding, w: Work) -> str:
    held = w.holding
    if held is None:
        return "I'm not holding anything."
    counter = u.counter if u.counter is not None else (_robot_counter(w))
    if counter is None:
        return "I found no free counter to put it on."
    emergency(w, f"Put {held} on counter {counter}", TaskType.PUTTING, item=held,
              targets=[counter], note="the robot puts down what it holds")
    return f"Okay, I'll put the {held} on counter {counter}."
