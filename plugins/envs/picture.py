"""An RGB picture of a kitchen state (numpy only), for `render_mode="rgb_array"`.

Each cell is `CELL` pixels square: floor, counters, pots, dispensers and serving windows
in flat colours; items as a small square in the middle of their cell; a pot's ingredients
as a bar that fills up (orange while cooking, green when ready); chefs as squares in their
role's colour (robot blue, human orange) with a dark notch on the side they face.
"""

from __future__ import annotations

import numpy as np

from hrtml_core.kitchen.layout import Layout, Tile
from hrtml_core.kitchen.state import KitchenState, Soup

CELL = 24
_TILE = {Tile.FLOOR: (235, 230, 220), Tile.COUNTER: (150, 110, 70), Tile.POT: (70, 70, 70),
         Tile.ONION: (230, 200, 60), Tile.TOMATO: (210, 60, 50), Tile.DISH: (245, 245, 245),
         Tile.SERVING: (90, 170, 90)}
_ITEM = {"onion": (240, 210, 40), "tomato": (220, 40, 30), "dish": (255, 255, 255),
         "soup": (200, 120, 40)}
_CHEF = {"robot": (50, 90, 200), "human": (230, 140, 40)}
_COOKING, _READY, _NOTCH = (240, 150, 30), (60, 200, 60), (20, 20, 20)


class Painter:
    """Paints states of one layout; the terrain is painted once."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.capacity = layout.rules.pot_capacity
        base = np.zeros((layout.height * CELL, layout.width * CELL, 3), dtype=np.uint8)
        for y, row in enumerate(layout.terrain):
            for x, ch in enumerate(row):
                self._fill(base, x, y, 1, 1, CELL - 2, CELL - 2, _TILE[Tile(ch)])
        self._base = base

    @staticmethod
    def _fill(img: np.ndarray, x: int, y: int, dx: int, dy: int, w: int, h: int,
              colour: tuple[int, int, int]) -> None:
        top, left = y * CELL + dy, x * CELL + dx
        img[top: top + h, left: left + w] = colour

    def _item(self, img: np.ndarray, x: int, y: int, item, in_pot: bool) -> None:
        if in_pot and isinstance(item, Soup):
            filled = (CELL - 6) * len(item.ingredients) // self.capacity
            self._fill(img, x, y, 3, CELL - 3 - filled, CELL - 6, filled, _ITEM["soup"])
            if item.cooking_tick >= 0:
                mark = _READY if item.cooking_tick >= item.cook_time else _COOKING
                self._fill(img, x, y, 3, 3, CELL - 6, 4, mark)
            return
        name = item if isinstance(item, str) else "soup"
        q = CELL // 3
        self._fill(img, x, y, q, q, q, q, _ITEM[name])

    def paint(self, state: KitchenState) -> np.ndarray:
        img = self._base.copy()
        for (x, y), item in state.objects.items():
            self._item(img, x, y, item, self.layout.tile((x, y)) == Tile.POT)
        for i, chef in enumerate(state.chefs):
            x, y = chef.cell
            self._fill(img, x, y, 3, 3, CELL - 6, CELL - 6, _CHEF[self.layout.seats.role(i)])
            dx, dy = chef.facing
            nx = (CELL - 6) // 2 + dx * (CELL // 2 - 4)
            ny = (CELL - 6) // 2 + dy * (CELL // 2 - 4)
            self._fill(img, x, y, nx, ny, 6, 6, _NOTCH)
            if chef.held is not None:
                self._item(img, x, y, chef.held, False)
        return img
