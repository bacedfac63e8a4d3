"""The word tables the rules backend reads a message with.

Items, actions, station words, negations, the answers to a clarifying
question: a phrasing that is read wrong is usually fixed by adding a row here.
"""

from __future__ import annotations

from typing import Literal

from hrtml_core.graph.subtask import ItemName, Role
from hrtml_core.kitchen.layout import Tile

ActionName = Literal["get", "put", "bring", "cook", "serve", "plate", "move", "pass", "use",
                     "do", "wait"]


def word_set(text: str) -> frozenset[str]:
    """A word table written as plain text, one space between words."""
    return frozenset(text.split())


ITEM_WORDS: dict[str, ItemName] = {
    "onion": "onion", "onions": "onion", "tomato": "tomato", "tomatoes": "tomato",
    "tomatos": "tomato", "dish": "dish", "dishes": "dish", "plate": "dish", "plates": "dish",
    "bowl": "dish", "bowls": "dish", "soup": "soup", "soups": "soup", "order": "soup",
    "orders": "soup", "meal": "soup", "meals": "soup",
}
PLURAL_ITEM_WORDS = frozenset({"onions", "tomatoes", "tomatos", "dishes", "plates", "bowls",
                               "soups", "orders", "meals"})
INGREDIENT_WORDS = frozenset({"ingredient", "ingredients", "veggies", "vegetables", "veg"})

ACTION_WORDS: dict[str, ActionName] = {
    "get": "get", "pick": "get", "grab": "get", "fetch": "get", "collect": "get",
    "gather": "get", "retrieve": "get", "take": "get", "picking": "get", "getting": "get",
    "grabbing": "get", "fetching": "get", "collecting": "get", "taking": "get",
    "put": "put", "place": "put", "drop": "put", "set": "put", "leave": "put",
    "deposit": "put", "load": "put", "add": "put", "throw": "put", "dump": "put",
    "insert": "put", "toss": "put", "putting": "put", "placing": "put", "loading": "put",
    "adding": "put", "fill": "put", "filling": "put", "drops": "put",
    "bring": "bring", "carry": "bring", "bringing": "bring", "carrying": "bring",
    "cook": "cook", "start": "cook", "begin": "cook", "boil": "cook", "operate": "cook",
    "cooking": "cook", "starting": "cook", "heat": "cook",
    "serve": "serve", "serving": "serve", "deliver": "serve", "delivering": "serve",
    "delivery": "serve", "deliveries": "serve", "submit": "serve", "plating": "plate",
    "move": "move", "step": "move", "go": "move", "walk": "move", "head": "move",
    "stand": "move", "moving": "move", "run": "move", "come": "move",
    "pass": "pass", "hand": "pass", "give": "pass", "share": "pass", "swap": "pass",
    "exchange": "pass", "slide": "pass", "transfer": "pass", "handoff": "pass",
    "passing": "pass", "handing": "pass", "send": "pass",
    "use": "use", "using": "use",
    "do": "do", "handle": "do", "manage": "do", "cover": "do", "doing": "do",
    "handling": "do", "ihandle": "do", "youhandle": "do", "skilled": "do", "prefer": "do",
    "like": "do", "love": "do", "enjoy": "do",
    "wait": "wait", "stay": "wait", "stop": "wait", "freeze": "wait", "hold": "wait",
    "pause": "wait",
}
SPECIFIC_ACTIONS = frozenset({"get", "put", "bring", "cook", "serve", "plate"})

NEGATIONS = frozenset({"not", "never", "no", "hate", "dislike", "bad", "terrible", "slow",
                       "suck", "cannot", "nobody", "worse", "awful"})
PRONOUNS = frozenset({"it", "them", "those", "these", "that", "this", "they"})
SINGULAR_MARKS = frozenset({"a", "an", "1", "another", "single", "that", "this", "the"})
GREETINGS = word_set("""
hi hello hey yo hiya howdy greetings thanks thank you cheers good job nice great well done
okay cool awesome lol haha sorry bye morning evening afternoon sure yes yeah yep no nope
fine alright right wow oops hmm um uh ah oh please team buddy mate robot partner friend
there again amazing perfect excellent love it how are doing going
""")
WH_WORDS = frozenset({"what", "where", "who", "why", "how", "which", "when", "whats"})
DIRECTION_WORDS = {"left": "left", "right": "right", "up": "up", "down": "down", "north": "up",
                   "south": "down", "east": "right", "west": "left", "upward": "up",
                   "downward": "down", "upwards": "up", "downwards": "down"}

PLURAL = {"onion": "onions", "tomato": "tomatoes", "dish": "dishes", "soup": "soups"}
ARTICLE = {"onion": "an onion", "tomato": "a tomato", "dish": "a dish", "soup": "the soup"}

Station = tuple[Tile, ...]
"""The tile kinds a station word names, in a fixed order: "pot" one, "dispensers" three."""
COUNTER: Station = (Tile.COUNTER,)
POT: Station = (Tile.POT,)
SERVING: Station = (Tile.SERVING,)
ONIONS: Station = (Tile.ONION,)
TOMATOES: Station = (Tile.TOMATO,)
DISHES: Station = (Tile.DISH,)
DISPENSERS: Station = (Tile.ONION, Tile.TOMATO, Tile.DISH)
STATIONS: Station = (Tile.POT, Tile.SERVING, *DISPENSERS)
"""Every interactable tile kind but the counter."""

STATION_TILES: dict[str, Station] = {
    "pot": POT, "pots": POT, "window": SERVING, "onionbox": ONIONS, "tomatobox": TOMATOES,
    "dishbox": DISHES, "dispenser": DISPENSERS, "dispensers": DISPENSERS, "onion": ONIONS,
    "onions": ONIONS, "tomato": TOMATOES, "tomatoes": TOMATOES, "tomatos": TOMATOES,
    "dish": DISHES, "dishes": DISHES, "plate": DISHES, "plates": DISHES, "bowl": DISHES,
    "bowls": DISHES,
}


def station_word(station: Station | None) -> str:
    """The name of a station of one tile kind ("pot", "onion dispenser"); else "station"."""
    return station[0].kind if station and len(station) == 1 else "station"


ID_KEYWORDS = (r"counters?|positions?|pos|spots?|tiles?|stations?|pots?|dispensers?|window"
               r"|ids?|numbers?|squares?|locations?|places?|onionbox|dishbox|tomatobox")
"""Words that introduce a position id ("counter 7", "pot #3")."""


# -- answers to a clarifying question ----------------------------------------

TYPE_ANSWERS: dict[int, frozenset[str]] = {
    1: frozenset({"1", "one", "type 1", "structure", "the structure", "structure change",
                  "plan", "the plan", "change the plan", "strategy", "the strategy", "graph",
                  "the graph", "handoff", "a handoff", "always", "permanent", "long term",
                  "for the whole game", "change the graph", "the first", "first", "1st"}),
    2: frozenset({"2", "two", "type 2", "preference", "a preference", "my preference",
                  "preferences", "who does what", "roles", "assignment", "who does it",
                  "the second", "second", "2nd", "change who does what", "who"}),
    3: frozenset({"3", "three", "type 3", "now", "do it now", "temporary", "a temporary task",
                  "temporary task", "do something now", "do it", "just do it", "once",
                  "right now", "the third", "third", "3rd", "something right now",
                  "do something right now", "just now", "now please", "one time"}),
}
WHO_ANSWERS: dict[str, Role] = {
    "me": "human", "i": "human", "i will": "human", "i do": "human", "myself": "human",
    "ihandle": "human", "i will do it": "human", "i will handle": "human",
    "i will do them": "human", "let me": "human",
    "you": "robot", "you do": "robot", "yourself": "robot", "robot": "robot",
    "the robot": "robot", "you will": "robot", "youhandle": "robot", "you do it": "robot",
    "you will do it": "robot", "you do them": "robot", "canyou": "robot",
}
FILLER_WORDS = frozenset({"please", "the", "a", "an", "it", "is", "type", "option", "number",
                          "okay", "uh", "um", "well", "so", "i", "mean", "would", "say", "go",
                          "with", "for", "just", "thanks"})
