"""Observations: Overcooked-AI's lossless encoding, and a flat featurised vector.

`LosslessEncoder` gives, for each chef, the (width, height, 26) stack of feature planes of
Overcooked-AI 1.1.0's `OvercookedGridworld.lossless_state_encoding` (same layers, same
order, same values, the observing chef's planes first), so a model trained on
Overcooked-AI's encoding reads these unchanged. The terrain planes are built once per layout;
a step only writes the chefs, the objects and the urgency plane.

`FlatEncoder` is hrtml's own flat vector for MLPs (not Overcooked-AI's `featurize_state`):
see docs/envs.md for its fields.
"""

from __future__ import annotations

import numpy as np

from hrtml_core.kitchen.actions import DIRECTIONS
from hrtml_core.kitchen.layout import Layout, Tile
from hrtml_core.kitchen.layout_overcooked import all_recipes
from hrtml_core.kitchen.state import KitchenState, Soup
from hrtml_core.planning.costs import cost_table

LOSSLESS_LAYERS: tuple[str, ...] = (
    "player_self_loc", "player_other_loc",
    *(f"player_self_orientation_{i}" for i in range(4)),
    *(f"player_other_orientation_{i}" for i in range(4)),
    "pot_loc", "counter_loc", "onion_disp_loc", "tomato_disp_loc", "dish_disp_loc", "serve_loc",
    "onions_in_pot", "tomatoes_in_pot", "onions_in_soup", "tomatoes_in_soup",
    "soup_cook_time_remaining", "soup_done", "dishes", "onions", "tomatoes", "urgency",
)
"""Overcooked-AI's layer order ("self" is the observing chef, its `primary_agent_idx`)."""

_L = {name: i for i, name in enumerate(LOSSLESS_LAYERS)}
_DIR = {d: i for i, d in enumerate(DIRECTIONS)}  # north, south, east, west, as Overcooked-AI
_TERRAIN_LAYER = {Tile.POT: "pot_loc", Tile.COUNTER: "counter_loc", Tile.ONION: "onion_disp_loc",
                  Tile.TOMATO: "tomato_disp_loc", Tile.DISH: "dish_disp_loc",
                  Tile.SERVING: "serve_loc"}
_ITEM_LAYER = {"dish": _L["dishes"], "onion": _L["onions"], "tomato": _L["tomatoes"]}
_ONIONS_IN_POT, _TOMATOES_IN_POT = _L["onions_in_pot"], _L["tomatoes_in_pot"]
_ONIONS_IN_SOUP, _TOMATOES_IN_SOUP = _L["onions_in_soup"], _L["tomatoes_in_soup"]
_COOK_LEFT, _DONE, _URGENCY = _L["soup_cook_time_remaining"], _L["soup_done"], _L["urgency"]
URGENCY_TICKS = 40
"""Overcooked-AI's urgency plane is all ones when fewer than 40 ticks are left."""

DTYPE = np.float32


def max_cook_time(layout: Layout) -> int:
    """The longest a soup can cook in this layout (start-state soups included)."""
    times = [layout.rules.soup_cook_time(r) for r in all_recipes(layout.rules.pot_capacity)]
    if layout.start is not None:
        times += [item.cook_time for _, item in layout.start.objects if isinstance(item, Soup)]
        times += [h.cook_time for h in layout.start.held if isinstance(h, Soup)]
    return max([1, *times])


class LosslessEncoder:
    """Both chefs' lossless encodings of a state (float32 arrays of shape (w, h, 26))."""

    def __init__(self, layout: Layout, horizon: int) -> None:
        self.horizon = horizon
        self.shape = (layout.width, layout.height, len(LOSSLESS_LAYERS))
        base = np.zeros(self.shape, dtype=DTYPE)
        for pos in layout.positions:
            base[pos.x, pos.y, _L[_TERRAIN_LAYER[pos.tile]]] = 1
        self._base = base
        self._stride = (base.shape[1] * base.shape[2], base.shape[2])  # flat offset of (x, y)
        self._pots = frozenset(p.cell for p in layout.pots)
        high = np.ones(self.shape, dtype=DTYPE)
        cap = layout.rules.pot_capacity
        for name in ("onions_in_pot", "tomatoes_in_pot", "onions_in_soup", "tomatoes_in_soup"):
            high[:, :, _L[name]] = cap
        high[:, :, _L["soup_cook_time_remaining"]] = max_cook_time(layout)
        self.low = np.zeros(self.shape, dtype=DTYPE)
        self.high = high

    def encode(self, state: KitchenState) -> tuple[np.ndarray, np.ndarray]:
        """(chef 0's planes, chef 1's planes): the terrain copied, the rest written at once."""
        stride = self._stride
        c0, c1 = state.chefs
        i0 = (c0.cell[0] * stride[0] + c0.cell[1] * stride[1])
        i1 = (c1.cell[0] * stride[0] + c1.cell[1] * stride[1])
        d0, d1 = _DIR[c0.facing], _DIR[c1.facing]
        # Planes of chef 0's view; chef 1's view swaps the two players' planes.
        idx0 = [i0, i1 + 1, i0 + 2 + d0, i1 + 6 + d1]
        idx1 = [i1, i0 + 1, i1 + 2 + d1, i0 + 6 + d0]
        vals = [1, 1, 1, 1]
        shared_idx: list[int] = []
        shared_vals: list[int] = []
        pots = self._pots
        for (x, y), item in state.objects.items():
            self._object(shared_idx, shared_vals, x * stride[0] + y * stride[1], item,
                         (x, y) in pots)
        for chef, base in ((c0, i0), (c1, i1)):
            if chef.held is not None:
                self._object(shared_idx, shared_vals, base, chef.held, False)
        enc0, enc1 = self._base.copy(), self._base.copy()
        np.put(enc0, idx0 + shared_idx, vals + shared_vals)
        np.put(enc1, idx1 + shared_idx, vals + shared_vals)
        if self.horizon - state.timestep < URGENCY_TICKS:
            enc0[:, :, _URGENCY] = 1
            enc1[:, :, _URGENCY] = 1
        return enc0, enc1

    @staticmethod
    def _object(idx: list[int], vals: list[int], at: int, item, in_pot: bool) -> None:
        """Write one object's planes at flat offset `at` (objects never share a cell)."""
        if type(item) is str:
            idx.append(at + _ITEM_LAYER[item])
            vals.append(1)
            return
        onions = item.ingredients.count("onion")
        tomatoes = len(item.ingredients) - onions
        if in_pot and item.cooking_tick < 0:
            idx += (at + _ONIONS_IN_POT, at + _TOMATOES_IN_POT)
            vals += (onions, tomatoes)
            return
        idx += (at + _ONIONS_IN_SOUP, at + _TOMATOES_IN_SOUP)
        vals += (onions, tomatoes)
        if in_pot:
            idx.append(at + _COOK_LEFT)
            vals.append(item.cook_time - item.cooking_tick)
            if item.cooking_tick >= item.cook_time:
                idx.append(at + _DONE)
                vals.append(1)
        else:  # out of a pot a soup counts as cooked, 0 ticks left
            idx.append(at + _DONE)
            vals.append(1)


_HELD = {None: 0, "onion": 1, "tomato": 2, "dish": 3}  # a soup is 4
_ITEMS_AT = {"onion": 0, "tomato": 1, "dish": 2}  # a soup is 3
_COST_TILES = (Tile.ONION, Tile.TOMATO, Tile.DISH, Tile.POT, Tile.SERVING)


class FlatEncoder:
    """A flat float32 vector per chef (the observing chef first); fields in docs/envs.md."""

    def __init__(self, layout: Layout, horizon: int) -> None:
        self.horizon = horizon
        self.pots = tuple(p.cell for p in layout.pots)
        self.counters = {p.cell: i for i, p in enumerate(layout.counters)}
        table = cost_table(layout)
        # (cell, facing) -> actions to face the nearest tile of each kind (-1: none, unreachable).
        self._costs: dict = {}
        worst = 0
        for cell in layout.free_cells:
            for facing in DIRECTIONS:
                row = []
                for tile in _COST_TILES:
                    found = [c for p in layout.positions_of(tile)
                             if (c := table.cost(cell, facing, p.id)) is not None]
                    row.append(min(found) if found else -1)
                worst = max(worst, *row)
                self._costs[(cell, facing)] = row
        cap, cook = layout.rules.pot_capacity, max_cook_time(layout)
        chef_high = [layout.width - 1, layout.height - 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, cap, cap,
                     *[worst] * len(_COST_TILES)]
        high = chef_high * 2 + [cap, cap, 1, 1, 1, cook] * len(self.pots) \
            + [1, 1, 1, 1] * len(self.counters) + [horizon, horizon, horizon]
        self.high = np.array(high, dtype=DTYPE)
        self.low = np.zeros_like(self.high)
        per_chef = len(chef_high)
        for k in range(2):
            self.low[k * per_chef + 13: (k + 1) * per_chef] = -1
        self.shape = self.high.shape

    def _chef(self, chef) -> list[float]:
        x, y = chef.cell
        facing = [0.0] * 4
        facing[_DIR[chef.facing]] = 1.0
        held = [0.0] * 5
        soup = chef.held if isinstance(chef.held, Soup) else None
        held[4 if soup is not None else _HELD[chef.held]] = 1.0
        onions = soup.ingredients.count("onion") if soup else 0
        tomatoes = len(soup.ingredients) - onions if soup else 0
        return [x, y, *facing, *held, onions, tomatoes, *self._costs[(chef.cell, chef.facing)]]

    def encode(self, state: KitchenState) -> tuple[np.ndarray, np.ndarray]:
        shared: list[float] = []
        for cell in self.pots:
            soup = state.objects.get(cell)
            if soup is None:
                shared += [0, 0, 0, 0, 0, 0]
                continue
            onions = soup.ingredients.count("onion")
            idle = soup.cooking_tick < 0
            ready = not idle and soup.cooking_tick >= soup.cook_time
            left = 0 if idle else soup.cook_time - soup.cooking_tick
            shared += [onions, len(soup.ingredients) - onions, float(idle),
                       float(not idle and not ready), float(ready), left]
        counters = [0.0] * (4 * len(self.counters))
        for cell, item in state.objects.items():
            i = self.counters.get(cell)
            if i is not None:
                counters[4 * i + (_ITEMS_AT[item] if type(item) is str else 3)] = 1.0
        tail = shared + counters + [min(state.timestep, self.horizon),
                                    max(0, self.horizon - state.timestep),
                                    min(state.served, self.horizon)]
        a, b = self._chef(state.chefs[0]), self._chef(state.chefs[1])
        return (np.array(a + b + tail, dtype=DTYPE), np.array(b + a + tail, dtype=DTYPE))

