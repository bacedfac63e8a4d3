"""The Overcooked-style kitchen: layouts, state, rules, scoring, rendering."""

from hrtml_core.kitchen.actions import ACTIONS, DIRECTION_OF, DIRECTIONS
from hrtml_core.kitchen.layout import Cell, Layout, Order, Position, Rules, Tile, Trial
from hrtml_core.kitchen.layout_files import builtin_layout_names, load_layout, parse_layout
from hrtml_core.kitchen.rules import ActionError, Kitchen
from hrtml_core.kitchen.state import Chef, Event, EventKind, KitchenState, Soup, StepResult

__all__ = [
    "ACTIONS", "DIRECTIONS", "DIRECTION_OF", "ActionError", "Cell", "Chef", "Event", "EventKind",
    "Kitchen", "KitchenState", "Layout", "Order", "Position", "Rules", "Soup", "StepResult",
    "Tile", "Trial", "builtin_layout_names", "load_layout", "parse_layout",
]
