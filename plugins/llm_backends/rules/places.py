"""Step 2 of reading a message: place phrases found, replaced by ``@k`` and resolved.

Coordinates, ids, "the counter next to the pot", "between us", "here": each
becomes a `Mention`, so the item words inside a place ("near the onions") are
not read as items. Ids and cells are checked against the layout; a described
counter becomes the nearest empty counter that both chefs can reach.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hrtml_plugins.llm_backends.rules.lexicon import (
    COUNTER,
    DISHES,
    DISPENSERS,
    ID_KEYWORDS,
    ONIONS,
    POT,
    SERVING,
    STATION_TILES,
    STATIONS,
    TOMATOES,
    Station,
)
from hrtml_plugins.llm_backends.rules.scene import Scene

from hrtml_core.graph.subtask import Role
from hrtml_core.kitchen.layout import Cell, Layout, Tile

_SIDES = r"left|right|top|bottom|upper|lower|leftmost|rightmost|topmost|bottommost"
_STATION_NOUNS = r"pots?|window|onionbox|tomatobox|dishbox|dispensers?"
_ITEM_AS_PLACE = r"onions?|tomato(?:e?s)?|dish(?:es)?|plates?|bowls?"
_NEAR_RELS = (r"right next to|next to|nearest to|closest to|close to|near|by|beside|besides"
              r"|in front of|around|alongside|nearest|closest")
_AT_RELS = r"at|from|on|in|into|to|towards|toward|onto|over|via|through|across|using|use"
TO_RELS = frozenset({"to", "into", "towards", "toward", "onto"})
VIA_RELS = frozenset({"over", "via", "through", "across", "using", "use"})
_COUNTER_NOUN = r"counters?|spot|table|place|space|surface|tile"
_CELL_KEYWORDS = r"counters?|pots?|positions?|spots?|cells?|tiles?|squares?|locations?|places?"

_PLACE_PATTERNS: list[tuple[str, re.Pattern[str]]] = [
    ("cell", re.compile(rf"(?:\b(?P<kw>{_CELL_KEYWORDS})\s+)?(?:(?:at|to|on)\s+)?"
                        r"\(\s*(?P<x>-?\d+)\s*,?\s*(?P<y>-?\d+)\s*\)")),
    ("id", re.compile(rf"(?:\b(?P<kw>{ID_KEYWORDS})\s*(?:#|number|no)?\s*|#\s*)"
                      r"(?P<n>-?\d+)\b(?!\s*,\s*\d)")),  # "-1" is no position, not 1
    ("cell", re.compile(rf"(?:\b(?P<kw>{_CELL_KEYWORDS})\s+)?(?:(?:at|to|on)\s+)?"
                        r"(?<![\w@])(?P<x>\d+)\s*,\s*(?P<y>\d+)\b")),
    ("id", re.compile(r"(?P<verb>\b(?:on|onto|over|via|through|using|use))\s+(?:the\s+)?"
                      r"(?P<n>\d+)\b(?!\s*(?:,\s*\d|steps?|cells?|onions?|tomato|dish|plate))")),
    ("near", re.compile(rf"(?:\b(?:the|a|an|that|this)\s+)?(?:(?:empty|free|closest|nearest|"
                        rf"clear)\s+)?(?:\b(?P<noun>{_COUNTER_NOUN}|one)\s+)?"
                        rf"\b(?P<rel>{_NEAR_RELS})\s+(?:the\s+|a\s+)?"
                        rf"(?:(?P<side>{_SIDES})\s+)?"
                        rf"(?P<st>{_STATION_NOUNS}|{_ITEM_AS_PLACE})\b")),
    ("at", re.compile(r"(?P<verb>\b(?:go|walk|move|head|run|come|step|stand|wait|stay))\s+"
                      r"(?:over\s+)?(?P<rel>to|towards|toward|by|near|next to|at|beside)\s+"
                      rf"(?:the\s+)?(?:(?P<side>{_SIDES})\s+)?"
                      rf"(?P<st>{_STATION_NOUNS}|{_ITEM_AS_PLACE})\b")),
    ("at", re.compile(rf"\b(?P<rel>{_AT_RELS})\s+(?:the\s+|a\s+)?(?:(?P<side>{_SIDES})\s+)?"
                      rf"(?P<st>{_STATION_NOUNS})\b")),
    ("at", re.compile(rf"\b(?:the\s+)?(?P<side>{_SIDES})\s+(?P<st>{_STATION_NOUNS})\b")),
    ("between", re.compile(r"\b(?:the\s+)?(?:(?:counters?|spot|one)\s+)?betweenus\b")),
    ("nearme", re.compile(r"\b(?:the\s+)?(?:(?:counters?|spot|one)\s+)?nearme\b")),
    ("nearyou", re.compile(r"\b(?:the\s+)?(?:(?:counters?|spot|one)\s+)?nearyou\b")),
    ("there", re.compile(r"\bthere\b(?!\s+(?:is|are)\b)")),
    ("counter", re.compile(r"(?:\b(?:the|a|an|that|this|some|any|one|your|my)\s+)?"
                           r"(?:(?:empty|free|closest|nearest|clear)\s+)?\bcounters?\b")),
]
"""Place phrases, tried in this order; each match becomes a token ``@k``."""

_KEYWORD_TILES: dict[str, Station] = {
    "counter": COUNTER, "counters": COUNTER, "pot": POT, "pots": POT, "window": SERVING,
    "dispenser": DISPENSERS, "dispensers": DISPENSERS, "onionbox": ONIONS, "tomatobox": TOMATOES,
    "dishbox": DISHES, "station": STATIONS, "stations": STATIONS,
}


@dataclass
class Mention:
    """A place phrase found in the message, before and after resolution."""

    kind: str
    """cell, id, near, at, between, nearme, nearyou, there, counter."""
    text: str
    keyword: str | None = None
    cell: Cell | None = None
    pid: int | None = None
    station: Station | None = None
    side: str | None = None
    relation: str | None = None
    # resolution
    tile: Tile | None = None
    floor: Cell | None = None
    error: str | None = None

    @property
    def counter_like(self) -> bool:
        """Whether this names (or describes) a counter to put an item on."""
        if self.kind in ("near", "between", "nearme", "nearyou", "there", "counter"):
            return True
        if self.kind == "at":
            return False
        if self.error:
            return self.keyword is not None and self.keyword.startswith("counter")
        return self.on_counter or self.floor is not None

    @property
    def on_counter(self) -> bool:
        """Resolved to a counter's position."""
        return self.tile is not None and self.tile.is_counter

    @property
    def on_station(self) -> bool:
        """Resolved to the position of a pot, a dispenser or the serving window."""
        return self.tile is not None and not self.tile.is_counter

    @property
    def kw_tiles(self) -> Station:
        """Tile kinds the keyword before an id or cell allows ("counter 7": a counter)."""
        return _KEYWORD_TILES.get(self.keyword or "", ())

    @property
    def station_like(self) -> bool:
        return self.kind == "at" or self.on_station


def extract_places(text: str) -> tuple[str, list[Mention]]:
    """Replace every place phrase by ``@k``; return the text and the mentions."""
    mentions: list[Mention] = []
    for kind, pattern in _PLACE_PATTERNS:
        def repl(m: re.Match[str], kind: str = kind) -> str:
            g = m.groupdict()
            mention = Mention(kind=kind, text=m.group(0).strip(), keyword=g.get("kw"))
            if kind == "cell":
                mention.cell = (int(g["x"]), int(g["y"]))
            elif kind == "id":
                mention.pid = int(g["n"])
            elif kind in ("near", "at"):
                mention.relation = g.get("rel")
                mention.station = STATION_TILES.get(g["st"], ())
                mention.side = g.get("side")
            mentions.append(mention)
            verb = g.get("verb") or ""
            return f" {verb} @{len(mentions) - 1} "
        text = pattern.sub(repl, text)
    return re.sub(r"\s+", " ", text).strip(), mentions


def _pick_side(positions: list[int], side: str | None, layout: Layout) -> list[int]:
    """The left/right/top/bottom one of several positions (all of them without a side)."""
    if not side or len(positions) < 2:
        return positions
    key = {"left": lambda p: layout.positions[p].x, "leftmost": lambda p: layout.positions[p].x,
           "right": lambda p: -layout.positions[p].x,
           "rightmost": lambda p: -layout.positions[p].x,
           "top": lambda p: layout.positions[p].y, "upper": lambda p: layout.positions[p].y,
           "topmost": lambda p: layout.positions[p].y,
           "bottom": lambda p: -layout.positions[p].y, "lower": lambda p: -layout.positions[p].y,
           "bottommost": lambda p: -layout.positions[p].y}[side]
    best = min(key(p) for p in positions)
    return [p for p in positions if key(p) == best]


def station_positions(layout: Layout, tiles: Station, side: str | None = None) -> list[int]:
    """Ids of the stations of these tile kinds, narrowed by a side word."""
    ids = [p.id for p in layout.positions if p.tile in tiles]
    return _pick_side(ids, side, layout)


def resolve(m: Mention, ctx: Scene) -> None:
    """Check a cell or id against the layout: the position there, a floor cell, or an error."""
    layout = ctx.layout
    if m.kind == "cell" and m.cell is not None:
        if not layout.in_bounds(m.cell):
            m.error = (f"There is no cell {m.cell} in this kitchen (it is {layout.width} wide "
                       f"and {layout.height} high)")
        elif m.cell in layout.position_at:
            pos = layout.position_at[m.cell]
            m.pid, m.tile = pos.id, pos.tile
        elif layout.is_free(m.cell):
            m.floor = m.cell
        else:
            m.error = f"{m.cell} is a wall"
    elif m.kind == "id" and m.pid is not None:
        if not 0 <= m.pid < len(layout.positions):
            m.error = (f"There is no position {m.pid} (ids run from 0 to "
                       f"{len(layout.positions) - 1})")
            return
        m.tile = layout.positions[m.pid].tile
    if m.kw_tiles and m.tile and m.tile not in m.kw_tiles and not m.error:
        m.error = f"Position {m.pid} is a {m.tile.kind}, not a {m.kw_tiles[0].kind}"


def nearest_counter(ctx: Scene, anchor: list[int] | None = None, near: Cell | None = None,
                    who_near: tuple[Role, ...] = (), both: bool = True,
                    exclude: frozenset[int] = frozenset()) -> int | None:
    """The empty counter that best matches a description.

    Near `anchor` stations: fewest actions from working at the station to
    working at the counter; near a floor cell: the counters next to it first;
    near chefs: the sum of their costs (with the larger one as tie-break, so
    "between us" is fair). Only counters both chefs can reach when `both`.
    """
    layout = ctx.layout
    best: tuple[float, ...] | None = None
    choice: int | None = None
    for p in layout.counters:
        if p.id in exclude or ctx.occupied(p.id):
            continue
        if both and not ctx.both_reach(p.id):
            continue
        if not both and ctx.reach("robot", p.id) is None:
            continue
        key: list[float] = []
        if anchor:
            legs = [ctx.costs.between(a, p.id) for a in anchor]
            known = [v for v in legs if v is not None]
            grid = min(abs(p.x - layout.positions[a].x) + abs(p.y - layout.positions[a].y)
                       for a in anchor)
            key += [min(known) if known else 999, grid]
        if near is not None:
            key.append(abs(p.x - near[0]) + abs(p.y - near[1]))
        if who_near:
            costs = [ctx.reach(w, p.id) or 0 for w in who_near]
            key += [sum(costs), max(costs)]
        key.append(p.id)
        if best is None or tuple(key) < best:
            best, choice = tuple(key), p.id
    return choice


def counter_for(m: Mention, ctx: Scene) -> tuple[int | None, str | None, str | None]:
    """The counter a mention stands for: (id or None for "you choose", a note, a problem)."""
    if m.error:
        return None, None, m.error
    if m.kind in ("cell", "id"):
        if m.on_counter:
            if not ctx.both_reach(m.pid):  # type: ignore[arg-type]
                return None, None, (f"Counter {m.pid} at {ctx.cell_text(m.pid)} is out of "
                                    f"reach for {_who_cannot(ctx, m.pid)}")  # type: ignore[arg-type]
            if ctx.occupied(m.pid):  # type: ignore[arg-type]
                return m.pid, f"counter {m.pid} has something on it", None
            return m.pid, None, None
        if m.floor is not None:
            pid = nearest_counter(ctx, near=m.floor)
            if pid is None:
                return None, None, f"There is no counter both of us can reach near {m.floor}"
            return pid, (f"{m.floor} is floor, so I'll use counter {pid} at "
                         f"{ctx.cell_text(pid)}"), None
        return None, None, (f"Position {m.pid} is a {m.tile.kind if m.tile else 'station'}, "
                            "not a counter")
    if m.kind == "near":
        anchor = station_positions(ctx.layout, m.station or (), m.side)
        if not anchor:
            return None, None, f"There is no {m.text.split()[-1]} in this kitchen"
        return nearest_counter(ctx, anchor=anchor), None, None
    if m.kind == "between":
        return nearest_counter(ctx, who_near=("robot", "human")), None, None
    if m.kind == "nearme":
        return nearest_counter(ctx, who_near=("human",)), None, None
    if m.kind == "nearyou":
        return nearest_counter(ctx, who_near=("robot",)), None, None
    return None, None, None


def _who_cannot(ctx: Scene, pid: int) -> str:
    robot, human = ctx.reach("robot", pid) is None, ctx.reach("human", pid) is None
    return "both of us" if robot and human else "me" if robot else "you"
