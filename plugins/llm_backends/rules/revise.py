"""Graph revisions for what the human said, without a language model.

`revise` turns an `Understanding` (see `language.py`) into the revisions
HRT-ML's Coordinator makes for each query type, plus one short sentence back:

- 2 preference: `SetNotes` with `preferred` on every matching subtask that is
  not done yet ("human prefers to get onions").
- 1 structure: one `InsertHandoff` per GETTING subtask of the item that is
  not done yet, through the named counter or, when none was named, the
  counter both chefs can reach with the cheapest route from where the item
  is got to where it goes. Dishes are handed off with `AddSubtask` +
  `SetParents` (their next step plates a soup, which `InsertHandoff` does not
  cover).
- 3 temporary: `AddEmergency` nodes for the robot. A chain ("bring me a
  dish" = get a dish, then put it on a counter) is several emergencies
  linked by `SetParents`, because `AddEmergency` always clears the parents.

Every answer is checked by applying it to a copy of the graph; an answer that
would not apply is replaced by an apology with no revisions, so the caller
never receives a revision the graph refuses.
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import pairwise

from hrtml_plugins.llm_backends.rules.language import (
    Assignment,
    Intent,
    Understanding,
    classify,
    matches,
    previous_unclear,
    understand,
)

from hrtml_core.graph.graph import GraphError, SubtaskGraph
from hrtml_core.graph.revisions import (
    AddEmergency,
    AddSubtask,
    InsertHandoff,
    Revision,
    SetNotes,
    SetParents,
)
from hrtml_core.graph.subtask import Chef, Status, Subtask, TaskType
from hrtml_core.kitchen.fluency import critical_cells
from hrtml_core.kitchen.layout import Cell
from hrtml_core.kitchen.state import Soup, item_name
from hrtml_core.reasoning.requests import RevisionAnswer, Situation

__all__ = ["classify", "make_way_cell", "previous_unclear", "revise", "revise_message"]

_PLURAL = {"onion": "onions", "tomato": "tomatoes", "dish": "dishes", "soup": "soups"}
_ARTICLE = {"onion": "an onion", "tomato": "a tomato", "dish": "a dish", "soup": "the soup"}
_MAX_REVISIONS = 12


# ============================================================ public API ====

def revise_message(situation: Situation, previous: str | None = None) -> RevisionAnswer:
    """Understand `situation.message` and revise `situation.graph` for it.

    `situation.query_type`, when set (the Coordinator classified the message
    already, maybe with another backend), fixes the type. `previous` is the
    earlier unclear message; by default it comes from `situation.history`.
    """
    if previous is None:
        previous = previous_unclear(situation.history, situation.message)
    u = understand(situation.message, situation.layout, situation.state, situation.robot,
                   previous=previous, query_type=situation.query_type)
    return revise(u, situation)


def revise(u: Understanding, situation: Situation) -> RevisionAnswer:
    """The revisions for `situation.graph` and one short sentence back to the human."""
    if u.query_type == 0:
        return RevisionAnswer(reply=(u.question or "Could you say that another way?")[:200])
    graph = situation.graph
    if graph is None:
        return RevisionAnswer(reply="I have no plan to change yet.")
    builders = {
        Intent.PREFERENCE: _preference, Intent.HANDOFF: _handoff, Intent.MAKE_WAY: _make_way,
        Intent.MOVE: _move, Intent.BRING: _bring, Intent.FETCH: _fetch,
        Intent.FILL_POT: _fill_pot, Intent.COOK: _cook, Intent.SERVE: _serve,
        Intent.DROP: _drop,
    }
    build = builders.get(u.intent)
    if build is None:
        return RevisionAnswer(reply="Could you say that another way?")
    w = _Work(situation, graph)
    reply = build(u, w)
    if u.notes and w.revisions:
        reply = _sentence("; ".join(u.notes)) + " " + reply
    revisions = w.revisions[:_MAX_REVISIONS]
    try:
        graph.copy().apply(revisions)
    except GraphError as err:
        return RevisionAnswer(reply=f"Sorry, I couldn't change the plan: {err}"[:200])
    return RevisionAnswer(reply=reply[:200], revisions=revisions)


def _sentence(text: str) -> str:
    text = text.strip()
    if not text:
        return text
    text = text[0].upper() + text[1:]
    return text if text.endswith((".", "!", "?")) else text + "."


# ======================================================== working state ====

class _Work:
    """The graph being revised, the revisions so far and the kitchen they are for."""

    def __init__(self, situation: Situation, graph: SubtaskGraph) -> None:
        self.s = situation
        self.graph = graph
        self.layout = situation.layout
        self.costs = situation.costs
        self.revisions: list[Revision] = []
        self.next_id = graph.next_id()
        self.holding = self.held("robot")
        """What the robot will hold after the temporary subtasks added so far."""

    def take_id(self, n: int = 1) -> int:
        first = self.next_id
        self.next_id += n
        return first

    def cell(self, who: Chef) -> Cell:
        return self.s.state.chefs[self.s.chef_index(who)].cell

    def held(self, who: Chef) -> str | None:
        return item_name(self.s.state.chefs[self.s.chef_index(who)].held)

    def reach(self, who: Chef, pid: int) -> int | None:
        return self.costs.cell_cost(self.cell(who), pid)

    def both_reach(self, pid: int) -> bool:
        return self.reach("robot", pid) is not None and self.reach("human", pid) is not None

    def empty(self, pid: int) -> bool:
        return self.layout.positions[pid].cell not in self.s.state.objects

    def tiles(self, s: Subtask) -> set[str]:
        return {self.layout.positions[t].tile.value for t in s.targets}

    def ids(self, tile: str) -> list[int]:
        return [p.id for p in self.layout.positions if p.tile.value == tile]

    def pots(self) -> list[tuple[int, Soup | None]]:
        return [(pid, self.s.state.objects.get(self.layout.positions[pid].cell))  # type: ignore[misc]
                for pid in self.ids("P")]

    def counters_holding(self, item: str) -> list[int]:
        return [pid for pid in self.ids("X")
                if item_name(self.s.state.objects.get(self.layout.positions[pid].cell)) == item]

    def cell_text(self, pid: int) -> str:
        p = self.layout.positions[pid]
        return f"({p.x}, {p.y})"


# ========================================================= 2 preference ====

def _preference(u: Understanding, w: _Work) -> str:
    """SetNotes + preferred on the open subtasks each assignment names."""
    claimed: set[int] = set()
    said: list[str] = []
    missing: list[str] = []
    ordered = sorted(u.assignments, key=lambda a: a.rest)  # "the rest" after the others
    for a in ordered:
        ids = [s.id for s in w.graph.subtasks if _open(s) and _wanted(a, s, w)
               and not (a.rest and (s.id in claimed or s.preferred is not None))]
        if not ids:
            missing.append(a.describe())
            continue
        claimed.update(ids)
        verb = "is good at" if a.skill else "prefers to"
        what = a.describe()
        if a.skill:
            what = _gerund(what)
        w.revisions.append(SetNotes(ids=ids, notes=f"{a.who} {verb} {what}"[:200],
                                    preferred=a.who))
        said.append(("you'll " if a.who == "human" else "I'll ") + a.describe())
    if not said:
        return (f"This plan has nothing left to {missing[0]}, so I changed nothing."
                if missing else "I found nothing to change.")
    reply = "Okay: " + " and ".join(said) + "."
    if missing:
        reply += f" (Nothing left to {missing[0]}.)"
    return reply


def _open(s: Subtask) -> bool:
    return s.status != Status.SUCCESS and not s.temporary


def _wanted(a: Assignment, s: Subtask, w: _Work) -> bool:
    tiles = w.tiles(s)
    if tiles == {"X"} and not (a.counters or a.everything or a.rest):
        return False  # hand-off nodes on counters only when a counter was named
    return matches(a, s.task_type, s.item, tiles)


def _gerund(phrase: str) -> str:
    words = phrase.split(" ", 1)
    verb = {"get": "getting", "put": "putting", "cook": "cooking", "serve": "serving",
            "carry": "carrying", "plate": "plating", "handle": "handling", "do": "doing"}
    return " ".join([verb.get(words[0], words[0])] + words[1:])


# ========================================================== 1 structure ====

def _handoff(u: Understanding, w: _Work) -> str:
    """One hand-off per open GETTING subtask of each item, through one counter."""
    replies: list[str] = []
    nothing: list[str] = []
    paired = len(u.counters) == len(u.items) > 1  # "onions and dishes on (5, 2) and (6, 2)"
    for k, item in enumerate(u.items):
        gets = _handoff_sources(item, w)
        if not gets:
            nothing.append(item)
            continue
        sources = sorted({t for g in gets for t in g.targets})
        dests = sorted({t for g in gets for k in _children(g, w) for t in k.targets})
        giver, taker = u.giver, u.taker
        if giver is None or taker is None:
            giver, taker = _guess_roles(giver, taker, sources, w)
        counter = u.counters[k] if paired else u.counter
        if counter is None:
            counter = (_counter_near(w, "human") if u.near_human
                       else _route_counter(sources, dests, giver, taker, w))
        if counter is None:
            replies.append(f"I found no counter we can both reach to pass the {_PLURAL[item]}.")
            continue
        for g in gets:
            if item == "dish":
                _dish_handoff(g, counter, giver, taker, w)
            else:
                w.revisions.append(InsertHandoff(after=g.id, counter=counter, giver=giver,
                                                 taker=taker))
                w.take_id(2)
        goal = _goal_words(item, dests, w)
        where = f"counter {counter}"
        if giver == "robot":
            replies.append(f"I'll put the {_PLURAL[item]} on {where} and you take them {goal}.")
        else:
            replies.append(f"You put the {_PLURAL[item]} on {where} and I'll take them {goal}.")
    if not w.revisions:
        if nothing:
            return (f"There are no {_PLURAL[nothing[0]]} left to get in this plan, so there is "
                    "nothing to pass.")
        return replies[0] if replies else "I found nothing to change."
    return "Okay: " + " ".join(replies)


def _handoff_sources(item: str, w: _Work) -> list[Subtask]:
    """Open GETTING subtasks of the item whose next step uses it away from a counter."""
    out = []
    for s in w.graph.subtasks:
        if s.task_type != TaskType.GETTING or s.item != item or not _open(s):
            continue
        if w.tiles(s) == {"X"}:
            continue  # already the taking side of a hand-off
        if _children(s, w):
            out.append(s)
    return out


def _children(s: Subtask, w: _Work) -> list[Subtask]:
    """The subtasks that use what `s` got: put the same item somewhere not a counter
    (for a dish: plate the soup)."""
    kids = [w.graph.get(k) for k in w.graph.children(s.id)]
    if s.item == "dish":
        return [k for k in kids if k.task_type == TaskType.GETTING and k.item == "soup"]
    return [k for k in kids if k.task_type == TaskType.PUTTING and k.item == s.item
            and w.tiles(k) != {"X"}]


def _dish_handoff(get: Subtask, counter: int, giver: Chef | None, taker: Chef | None,
                  w: _Work) -> None:
    """A dish goes through a counter: put it there, pick it up, then plate."""
    put_id = w.take_id()
    take_id = w.take_id()
    w.revisions.append(AddSubtask(subtask=Subtask(
        id=put_id, name=f"Put dish on counter {counter}", task_type=TaskType.PUTTING,
        item="dish", targets=[counter], parents=[get.id], preferred=giver, soup=get.soup,
        notes=f"hand-off: {giver} puts it here" if giver else "")))
    w.revisions.append(AddSubtask(subtask=Subtask(
        id=take_id, name=f"Get dish from counter {counter}", task_type=TaskType.GETTING,
        item="dish", targets=[counter], parents=[put_id], preferred=taker, soup=get.soup,
        notes=f"hand-off: {taker} takes it from here" if taker else "")))
    for kid in _children(get, w):
        parents = [take_id if p == get.id else p for p in kid.parents]
        w.revisions.append(SetParents(id=kid.id, parents=parents))
        if taker:
            w.revisions.append(SetNotes(ids=[kid.id], notes=f"{taker} plates with the dish "
                                        f"from counter {counter}", preferred=taker))
    if giver:
        w.revisions.append(SetNotes(ids=[get.id], notes=f"{giver} gets the dish for the "
                                    f"hand-off on counter {counter}", preferred=giver))


def _guess_roles(giver: Chef | None, taker: Chef | None, sources: list[int],
                 w: _Work) -> tuple[Chef, Chef]:
    """Who gives when the human did not say: the chef nearer to where the item comes from."""
    if giver is not None:
        return giver, "human" if giver == "robot" else "robot"
    if taker is not None:
        return ("human" if taker == "robot" else "robot"), taker

    def near(who: Chef) -> int:
        costs = [w.reach(who, s) for s in sources]
        return min((c for c in costs if c is not None), default=10_000)

    return ("robot", "human") if near("robot") <= near("human") else ("human", "robot")


def _route_counter(sources: list[int], dests: list[int], giver: Chef, taker: Chef,
                   w: _Work) -> int | None:
    """The empty counter both chefs reach with the cheapest source -> counter -> goal route.

    Ties go to the counter that splits the route most evenly, then to the one
    nearest both chefs, then to the lower id.
    """
    best: tuple[int, ...] | None = None
    choice: int | None = None
    for pid in w.ids("X"):
        if not w.empty(pid) or not w.both_reach(pid):
            continue
        first = _cheapest(w.costs.between(s, pid) for s in sources)
        second = _cheapest(w.costs.between(pid, d) for d in dests)
        if first is None or second is None:
            continue
        chefs = (w.reach(giver, pid) or 0) + (w.reach(taker, pid) or 0)
        key = (first + second, max(first, second), chefs, pid)
        if best is None or key < best:
            best, choice = key, pid
    return choice


def _cheapest(values: Iterable[int | None]) -> int | None:
    known = [v for v in values if v is not None]
    return min(known) if known else None


def _goal_words(item: str, dests: list[int], w: _Work) -> str:
    tiles = {w.layout.positions[d].tile.value for d in dests}
    if item == "dish":
        return "to plate the soup"
    if tiles == {"S"}:
        return "to the serving window"
    if tiles == {"P"}:
        return "to the pot"
    return "on from there"


def _counter_near(w: _Work, who: Chef, exclude: Iterable[int] = ()) -> int | None:
    """The empty counter nearest to a chef that both chefs can reach."""
    skip = set(exclude)
    options = [pid for pid in w.ids("X") if pid not in skip and w.empty(pid)
               and w.both_reach(pid)]
    if not options:
        return None
    return min(options, key=lambda p: (w.reach(who, p), w.reach("robot", p), p))


# ========================================================== 3 temporary ====

def _emergency(w: _Work, name: str, task_type: TaskType, item: str | None = None,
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


def _chain(w: _Work, ids: list[int]) -> None:
    """Make each temporary subtask wait for the one before (AddEmergency clears parents)."""
    for before, after in pairwise(ids):
        w.revisions.append(SetParents(id=after, parents=[before]))


def _move(u: Understanding, w: _Work) -> str:
    cell = u.cell
    if cell is None or not w.layout.is_free(cell):
        return "I can't stand there. Which floor cell should I go to?"
    if cell == w.cell("robot"):
        return f"I'm already at {cell}."
    _emergency(w, f"Move to {cell}", TaskType.MOVING, destination=cell,
               note=f"the robot walks to {cell}, as the human asked")
    extra = " (you are standing there now)" if cell == w.cell("human") else ""
    return f"Okay, I'll move to {cell}{extra}."


def make_way_cell(situation: Situation) -> Cell | None:
    """Where the robot steps to when asked to get out of the way (None: nowhere to go).

    The choice: among the free cells the robot can reach (not its own, not the
    human's), prefer, in this order, one that is on none of the human's
    shortest paths to its next targets (each target's nearest working cell), one that is not a critical cell (where
    standing would cut the kitchen in two), one not right next to the human;
    then the nearest for the robot, then the farthest from the human. The
    human's next targets are its assigned subtask's, else those of the ready
    subtasks the robot is not preferred for, else every station.
    """
    graph = situation.graph
    if graph is None:
        graph = SubtaskGraph([], situation.layout, None)
    return _make_way_cell(_Work(situation, graph))


def _make_way_cell(w: _Work) -> Cell | None:
    costs, layout = w.costs, w.layout
    robot, human = w.cell("robot"), w.cell("human")
    on_path: set[Cell] = {human}
    goals = [g for cells in _human_goal_cells(w) for g in _nearest(human, cells, w)]
    for goal in goals:
        total = costs.distance(human, goal)
        for c in layout.free_cells:
            a, b = costs.distance(human, c), costs.distance(c, goal)
            if a is not None and b is not None and total is not None and a + b == total:
                on_path.add(c)
    critical = set(critical_cells(layout))
    options = [c for c in layout.free_cells if c not in (robot, human)
               and costs.distance(robot, c) is not None]
    if not options:
        return None

    def score(c: Cell) -> tuple:
        adjacent = abs(c[0] - human[0]) + abs(c[1] - human[1]) <= 1
        away = costs.distance(human, c)
        return (c in on_path, c in critical, adjacent, costs.distance(robot, c),
                -(away if away is not None else 99), c)

    return min(options, key=score)


def _human_goal_cells(w: _Work) -> list[list[Cell]]:
    """For each position the human may head for next, the cells it works it from."""
    graph = w.graph
    targets: list[int] = []
    assigned = w.s.assigned.get("human") if w.s.assigned else None
    if assigned is not None and assigned in graph:
        targets = list(graph.get(assigned).targets)
    if not targets:
        targets = [t for s in graph.ready() if s.preferred != "robot" and not s.temporary
                   for t in s.targets]
    if not targets:
        targets = [p.id for p in w.layout.positions if p.tile.value != "X"]
    return [[cell for cell, _ in w.costs.goal_states(t)] for t in dict.fromkeys(targets)]


def _nearest(start: Cell, cells: list[Cell], w: _Work) -> list[Cell]:
    """The cells among `cells` at the least walking distance from `start`."""
    dists = [(w.costs.distance(start, c), c) for c in cells]
    known = [(d, c) for d, c in dists if d is not None]
    if not known:
        return []
    best = min(d for d, _ in known)
    return [c for d, c in known if d == best]


def _make_way(u: Understanding, w: _Work) -> str:
    cell = _make_way_cell(w)
    if cell is None:
        return "Sorry, I have nowhere to go from here."
    _emergency(w, f"Move out of the way to {cell}", TaskType.MOVING, destination=cell,
               note="the robot steps out of the human's way")
    return f"Sorry! Moving out of your way, to {cell}."


def _drop_first(w: _Work, keep: str | None = None) -> list[int]:
    """If the robot holds something it must not carry into the task, put it down first."""
    held = w.holding
    if held is None or held == keep:
        return []
    counter = _counter_near(w, "robot")
    if counter is None:
        counter = _robot_counter(w)
    if counter is None:
        return []
    nid = _emergency(w, f"Put {held} on counter {counter}", TaskType.PUTTING, item=held,
                     targets=[counter], note="the robot frees its hands first")
    return [nid]


def _robot_counter(w: _Work, exclude: Iterable[int] = ()) -> int | None:
    skip = set(exclude)
    options = [p for p in w.ids("X") if p not in skip and w.empty(p)
               and w.reach("robot", p) is not None]
    return min(options, key=lambda p: (w.reach("robot", p), p)) if options else None


def _sources(item: str, w: _Work, exclude: Iterable[int] = ()) -> list[int]:
    """Where the robot can get the item: its dispensers and counters it lies on."""
    tile = {"onion": "O", "tomato": "T", "dish": "D"}.get(item)
    skip = set(exclude)
    found = ([p for p in w.ids(tile) if p not in skip] if tile else []) + \
        [p for p in w.counters_holding(item) if p not in skip]
    reachable = [p for p in found if w.reach("robot", p) is not None]
    return reachable or found


def _get_steps(item: str, w: _Work, exclude: Iterable[int] = ()) -> list[int] | None:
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
            steps.append(_emergency(w, "Get dish", TaskType.GETTING, item="dish",
                                    targets=_sources("dish", w)))
        steps.append(_emergency(w, "Get soup from pot", TaskType.GETTING, item="soup",
                                targets=ready))
        return steps
    sources = _sources(item, w, exclude)
    if not sources:
        return None
    steps.append(_emergency(w, f"Get {item}", TaskType.GETTING, item=item, targets=sources))
    return steps


def _bring(u: Understanding, w: _Work) -> str:
    """Get the item and leave it on a counter: the one named, else the nearest to the human.

    "bring me two onions" makes two rounds, onto two counters near the human.
    """
    item = u.items[0]
    times = 1 if u.counter is not None else max(1, min(u.count or 1, 3))
    counters: list[int] = []
    steps: list[int] = []
    for _ in range(times):
        counter = u.counter if u.counter is not None else _counter_near(w, "human", counters)
        if counter is None:
            break
        got = _get_steps(item, w, exclude=[counter, *counters])
        if got is None:
            return ("There is no soup cooking yet, so I can't bring you one." if item == "soup"
                    else f"I can't get {_ARTICLE[item]} right now.")
        steps += got
        steps.append(_emergency(w, f"Put {item} on counter {counter}", TaskType.PUTTING,
                                item=item, targets=[counter],
                                note=f"the robot brings the human {_ARTICLE[item]}"))
        counters.append(counter)
    if not counters:
        return "I found no counter we can both reach to leave it on."
    _chain(w, steps)
    where = " and ".join(f"counter {c} {w.cell_text(c)}" for c in counters)
    what = _ARTICLE[item] if len(counters) == 1 else f"{len(counters)} {_PLURAL[item]}"
    if u.near_human or u.counter is None:
        return f"On it: I'll bring you {what} on {where}."
    return f"On it: I'll put {what} on {where}."


def _fetch(u: Understanding, w: _Work) -> str:
    item = u.items[0]
    if w.holding == item:
        return f"I'm already holding {_ARTICLE[item]}."
    steps = _get_steps(item, w)
    if not steps:
        return f"I can't get {_ARTICLE[item]} right now."
    _chain(w, steps)
    return f"On it: I'll grab {_ARTICLE[item]}."


def _open_pots(w: _Work, named: list[int]) -> list[int]:
    """Pots that can take another ingredient, the ones already started on first."""
    capacity = w.layout.rules.pot_capacity
    pots = [(pid, soup) for pid, soup in w.pots() if not named or pid in named]
    usable = [(pid, soup) for pid, soup in pots
              if soup is None or (soup.is_idle and len(soup.ingredients) < capacity)]
    started = [pid for pid, soup in usable if soup is not None and soup.ingredients]
    return started or [pid for pid, _ in usable]


def _fill_pot(u: Understanding, w: _Work) -> str:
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
            return f"I can't get {_ARTICLE[item]} right now."
        steps += got
        steps.append(_emergency(w, f"Put {item} in pot", TaskType.PUTTING, item=item,
                                targets=pots, note=f"the robot adds {_ARTICLE[item]} to the "
                                "pot"))
    _chain(w, steps)
    which = f"pot {pots[0]}" if len(pots) == 1 else "the pot"
    what = _ARTICLE[item] if times == 1 else f"{times} {_PLURAL[item]}"
    return f"On it: {what} into {which}."


def _cook(u: Understanding, w: _Work) -> str:
    pots = [(pid, soup) for pid, soup in w.pots() if not u.targets or pid in u.targets]
    ready = [pid for pid, soup in pots if soup is not None and soup.is_idle and soup.ingredients]
    if not ready:
        if any(soup is not None and not soup.is_idle for _, soup in pots):
            return "The pot is already cooking."
        return ("The pot is empty, so there is nothing to start yet; it gets started once "
                "the ingredients are in.")
    steps = _drop_first(w)
    steps.append(_emergency(w, "Start cooking", TaskType.OPERATING, targets=ready,
                            note="the robot starts the pot now, as the human asked"))
    _chain(w, steps)
    return f"Okay, starting pot {ready[0]} now." if len(ready) == 1 else \
        "Okay, starting the pot now."


def _serve(u: Understanding, w: _Work) -> str:
    windows = w.ids("S")
    if w.holding != "soup":
        steps = _get_steps("soup", w)
        if steps is None:
            return "There is no soup cooking yet, so there is nothing to serve."
    else:
        steps = []
    steps.append(_emergency(w, "Serve soup", TaskType.PUTTING, item="soup", targets=windows,
                            note="the robot serves the soup now, as the human asked"))
    _chain(w, steps)
    return "On it: I'll serve the soup."


def _drop(u: Understanding, w: _Work) -> str:
    held = w.holding
    if held is None:
        return "I'm not holding anything."
    counter = u.counter if u.counter is not None else (_robot_counter(w))
    if counter is None:
        return "I found no free counter to put it on."
    _emergency(w, f"Put {held} on counter {counter}", TaskType.PUTTING, item=held,
               targets=[counter], note="the robot puts down what it holds")
    return f"Okay, I'll put the {held} on counter {counter}."
