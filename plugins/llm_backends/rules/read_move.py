"""Reading query type 3, moves: "get out of my way", "go to (3, 1)", "move left".

The robot walks to a floor cell: the one named, one next to a named tile, or a
few steps one way; where to step aside to is left to `revise` (it needs the graph).
"""

from __future__ import annotations

from hrtml_plugins.llm_backends.rules.clauses import Clause, mention_list
from hrtml_plugins.llm_backends.rules.lexicon import SPECIFIC_ACTIONS
from hrtml_plugins.llm_backends.rules.meaning import Intent, Understanding
from hrtml_plugins.llm_backends.rules.places import Mention, station_positions
from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.kitchen.actions import DIRECTION_OF
from hrtml_core.kitchen.layout import Cell


def read_move(message: str, clauses: list[Clause], mentions: list[Mention], ctx: Scene,
              forced: bool) -> Understanding | str | None:
    """3: "move", "get out of my way", "go to (3, 1)", "move left", "go to the pot"."""
    # a clause with a destination ("you're in my way, go left") wins over a plain "move"
    clauses = sorted(clauses, key=lambda c: not (c.places or c.stations or c.direction))
    make_way = Understanding(message=message, query_type=3, intent=Intent.MAKE_WAY,
                             who="robot", actions=["move"])
    for c in clauses:
        if "move" not in c.actions or c.subject not in (None, "robot") or c.negated:
            continue
        if set(c.actions) & (SPECIFIC_ACTIONS | {"pass"}):
            continue
        dest = _destination(message, c, mentions, ctx)
        if "makeway" in c.tokens:
            # "you're blocking me, go left": the named place if it works, else just step aside
            return dest if isinstance(dest, Understanding) else make_way
        if dest is not None:
            return dest
        if not [t for t in c.tokens if t not in _MOVE_FILLER]:
            return make_way
        return "Where should I go? Give me a cell, like \"go to (3, 2)\"."
    return None


def _destination(message: str, c: Clause, mentions: list[Mention],
                 ctx: Scene) -> Understanding | str | None:
    """The move a clause names: to a place, next to a station, or a few steps one way."""
    robot_cell = ctx.cell_of("robot")
    for m in mention_list(c, mentions):
        if m.error:
            return f"{m.error}. Where should I go? (say \"go to (3, 2)\")"
        if m.kind == "there":
            continue
        cell, note = _floor_for(m, ctx)
        if cell is None:
            return note or "Where should I go? (say \"go to (3, 2)\")"
        if ctx.costs.distance(robot_cell, cell) is None:
            return f"I can't reach {cell} from where I am. Where should I go instead?"
        return Understanding(message=message, query_type=3, intent=Intent.MOVE, who="robot",
                             actions=["move"], cell=cell, notes=[note] if note else [])
    if c.stations:
        cell = _floor_next_to(station_positions(ctx.layout, c.stations[0]), ctx)
        if cell is not None:
            return Understanding(message=message, query_type=3, intent=Intent.MOVE,
                                 who="robot", actions=["move"], cell=cell)
    if c.direction is not None:
        cell = _walk(robot_cell, c.direction, c.steps, ctx)
        if cell is None:
            return f"I can't move {c.direction} from {robot_cell}. Where should I go instead?"
        return Understanding(message=message, query_type=3, intent=Intent.MOVE, who="robot",
                             actions=["move"], cell=cell)
    return None


_MOVE_FILLER = frozenset({"please", "canyou", "now", "a", "bit", "little", "move", "step", "go",
                          "just", "over", "okay", "hey", "robot", "you", "again", "away",
                          "somewhere", "else", "thanks", "sorry", "can", "it"})


def _floor_for(m: Mention, ctx: Scene) -> tuple[Cell | None, str | None]:
    """The floor cell a move mention means: the cell itself, or a free cell next to a tile."""
    if m.floor is not None:
        return m.floor, None
    if m.pid is not None:
        cell = _floor_next_to([m.pid], ctx)
        if cell is None:
            return None, f"Nobody can stand next to position {m.pid}. Where should I go?"
        return cell, f"I'll stand next to the {m.tile.kind if m.tile else 'counter'} at {cell}"
    if m.kind in ("near", "at") and m.station:
        cell = _floor_next_to(station_positions(ctx.layout, m.station, m.side), ctx)
        return cell, None
    if m.kind == "nearme":
        return _floor_near_cell(ctx.cell_of("human"), ctx), None
    if m.kind == "between":
        r, h = ctx.cell_of("robot"), ctx.cell_of("human")
        return _floor_near_cell(((r[0] + h[0]) // 2, (r[1] + h[1]) // 2), ctx), None
    return None, None


def _floor_next_to(ids: list[int], ctx: Scene) -> Cell | None:
    """The free cell next to any of these tiles that the robot reaches soonest."""
    robot_cell = ctx.cell_of("robot")
    human_cell = ctx.cell_of("human")
    best: tuple[int, Cell] | None = None
    for pid in ids:
        for cell, _ in ctx.costs.goal_states(pid):
            if cell == human_cell:
                continue
            d = ctx.costs.distance(robot_cell, cell)
            if d is not None and (best is None or (d, cell) < best):
                best = (d, cell)
    return best[1] if best else None


def _floor_near_cell(target: Cell, ctx: Scene) -> Cell | None:
    """The free cell nearest to a cell (not the human's own cell) that the robot can reach."""
    robot_cell, human_cell = ctx.cell_of("robot"), ctx.cell_of("human")
    options = [c for c in ctx.layout.free_cells if c != human_cell
               and ctx.costs.distance(robot_cell, c) is not None]
    if not options:
        return None
    return min(options, key=lambda c: (abs(c[0] - target[0]) + abs(c[1] - target[1]), c))


def _walk(start: Cell, direction: str, steps: int, ctx: Scene) -> Cell | None:
    dx, dy = DIRECTION_OF[direction]
    cell = start
    for _ in range(steps):
        nxt = (cell[0] + dx, cell[1] + dy)
        if not ctx.layout.is_free(nxt) or nxt == ctx.cell_of("human"):
            break
        cell = nxt
    return None if cell == start else cell
