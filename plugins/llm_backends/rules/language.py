"""What a human chat message means, without a language model.

This is the "ear" of the model-free `rules` backend: the robot people meet
when no API key is set. It turns one chat message into an `Understanding`:
HRT-ML's query type (1 change the plan's structure, 2 state a preference,
3 ask for a temporary subtask, 0 unsure) plus the entities the graph revision
needs (items, actions, who, position ids, a floor cell).

It works in small explicit steps, each a table or a short function, so a
phrasing that goes wrong can be traced and fixed by adding a row:

1. `normalize`: lowercase, expand contractions and chat slang, fix small
   typos of the words that matter ("onoin", "conter"), and fold multi-word
   phrases into single tokens ("out of my way" -> ``makeway``).
2. `_extract_places`: find place phrases (coordinates, ids, "the counter next
   to the pot", "between us", "here") and replace each with ``@k``, so the
   item words inside them ("near the onions") are not read as items.
3. `_clauses`: split the message into clauses, each with a subject
   (the speaker "I" is the human, "you" is the robot, an imperative is
   addressed to the robot), its actions, items and places.
4. `_decide`: pick the query type from the clauses, most specific first:
   make way / move, hand-off (structure), a one-off request (temporary),
   who does what (preference); anything else is 0 with a clarifying
   question that names what was missing.

Places are resolved against the layout and the state: ids and cells are
checked, "the counter next to the pot" becomes the nearest empty counter to
that pot that both chefs can reach. What needs the subtask graph (the
hand-off counter with the cheapest route when none was named, where to step
aside to) is left to `revise`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import StrEnum
from itertools import pairwise
from typing import TYPE_CHECKING, Literal

from pydantic import BaseModel, Field

from hrtml_core.graph.subtask import Chef, ItemName, TaskType
from hrtml_core.kitchen.actions import DIRECTION_OF
from hrtml_core.kitchen.layout import Cell, Layout
from hrtml_core.kitchen.state import KitchenState, item_name
from hrtml_core.planning.costs import CostTable, cost_table
from hrtml_core.reasoning.requests import Classification

if TYPE_CHECKING:
    from hrtml_core.reasoning.requests import Situation

QueryType = Literal[0, 1, 2, 3]
ActionName = Literal["get", "put", "bring", "cook", "serve", "plate", "move", "pass", "use",
                     "do", "wait"]

GENERIC_QUESTION = ("Do you want me to change who does what, or should I do something "
                    "right now?")


class Intent(StrEnum):
    """The finer reading behind a query type (what `revise` builds)."""

    UNCLEAR = "unclear"
    PREFERENCE = "preference"
    """2: who should do which subtasks."""
    HANDOFF = "handoff"
    """1: route an item through a counter, one chef giving, the other taking."""
    MAKE_WAY = "make_way"
    """3: the robot steps out of the human's way."""
    MOVE = "move"
    """3: the robot walks to a named cell."""
    BRING = "bring"
    """3: the robot gets an item and puts it on a counter (near the human by default)."""
    FETCH = "fetch"
    """3: the robot picks an item up."""
    FILL_POT = "fill_pot"
    """3: the robot gets an ingredient and puts it in a pot."""
    COOK = "cook"
    """3: the robot starts a pot."""
    SERVE = "serve"
    """3: the robot plates (if needed) and serves a soup."""
    DROP = "drop"
    """3: the robot puts down what it holds."""


INTENT_TYPE: dict[Intent, QueryType] = {
    Intent.UNCLEAR: 0, Intent.HANDOFF: 1, Intent.PREFERENCE: 2,
    Intent.MAKE_WAY: 3, Intent.MOVE: 3, Intent.BRING: 3, Intent.FETCH: 3,
    Intent.FILL_POT: 3, Intent.COOK: 3, Intent.SERVE: 3, Intent.DROP: 3,
}


class Assignment(BaseModel):
    """One "who does what" of a preference: `who` should do the matching subtasks."""

    who: Chef
    items: list[ItemName] = Field(default_factory=list)
    actions: list[ActionName] = Field(default_factory=list)
    stations: list[str] = Field(default_factory=list,
                                description="Tile letters named without an item (P, S, ...).")
    everything: bool = False
    rest: bool = False
    """"you do the rest": every subtask nobody prefers yet."""
    skill: bool = False
    """"I am good at ...": the notes say so instead of "prefers"."""
    counters: bool = False
    """The clause named a counter: hand-off nodes on counters match too."""

    def describe(self) -> str:
        """A short verb phrase: "get onions", "cook", "handle dishes"."""
        return describe_work(self.items, self.actions, self.stations, self.everything,
                             self.rest)


class Understanding(BaseModel):
    """What one message means: the query type, the intent and its entities."""

    message: str
    query_type: QueryType
    intent: Intent = Intent.UNCLEAR
    question: str = Field(default="", max_length=200)
    """For query type 0: what to ask the human."""
    items: list[ItemName] = Field(default_factory=list)
    actions: list[ActionName] = Field(default_factory=list)
    who: Chef | None = None
    """Who the message is about doing the work (the first clause's subject)."""
    assignments: list[Assignment] = Field(default_factory=list)
    giver: Chef | None = None
    taker: Chef | None = None
    counter: int | None = None
    """A counter position id the human named (a hand-off or where to put an item)."""
    counters: list[int] = Field(default_factory=list)
    """Every counter named, in order: with one per item, item k goes over counter k."""
    count: int | None = 1
    """How many of the item a temporary request is for (None: "fill the pot", as many as fit)."""
    targets: list[int] = Field(default_factory=list)
    """Station position ids the human named (which pot to fill or start)."""
    positions: list[int] = Field(default_factory=list)
    """Every position id the message named or described ("the counter by the pot"), resolved."""
    cell: Cell | None = None
    """The floor cell of a move."""
    near_human: bool = False
    """The human said "here" / "near me": counters near the human are meant."""
    notes: list[str] = Field(default_factory=list)
    """How places were read (said back to the human in the reply)."""


# =============================================================== tables ====

# -- 1. normalization ------------------------------------------------------

def _words(text: str) -> frozenset[str]:
    """A word table written as plain text, one space between words."""
    return frozenset(text.split())


_APOSTROPHES = re.compile(r"[’‘`´]")

_CONTRACTIONS: list[tuple[str, str]] = [
    (r"\bi\s*'\s*ll\b", "i will"), (r"\bi\s*'\s*m\b", "i am"), (r"\bi\s*'\s*d\b", "i would"),
    (r"\bi\s*'\s*ve\b", "i have"), (r"\byou\s*'\s*ll\b", "you will"),
    (r"\byou\s*'\s*re\b", "you are"), (r"\byou\s*'\s*d\b", "you would"),
    (r"\byou\s*'\s*ve\b", "you have"), (r"\bwe\s*'\s*ll\b", "we will"),
    (r"\blet\s*'\s*s\b", "let us"), (r"\bcan\s*'\s*t\b", "cannot"),
    (r"\bwon\s*'\s*t\b", "will not"), (r"\b(\w+)n\s*'\s*t\b", r"\1 not"),
    (r"\b(it|that|what|where|who|there|here|how)\s*'\s*s\b", r"\1 is"),
    (r"'s\b", ""), (r"'", " "),
    # the same, typed without apostrophes
    (r"(^|[.,;!?]\s*|\band\s+|\bbut\s+|\bok\s+|\bokay\s+|\bso\s+)ill\b", r"\1i will"),
    (r"\bim\b", "i am"), (r"\bive\b", "i have"), (r"\bid (like|love|rather|prefer)\b",
                                                   r"i would \1"),
    (r"\byoull\b", "you will"), (r"\byoure\b", "you are"), (r"\blets\b", "let us"),
    (r"\b(do|does|did|is|are|should|would|could)nt\b", r"\1 not"), (r"\bcant\b", "cannot"),
    (r"\bwont\b", "will not"),
]

_SLANG: list[tuple[str, str]] = [
    (r"\bu\b", "you"), (r"\bur\b", "your"), (r"\bya\b", "you"), (r"\bpl[sz]e?\b", "please"),
    (r"\bthx\b|\bthanx\b|\bty\b", "thanks"), (r"\bgimme\b", "give me"),
    (r"\blemme\b", "let me"), (r"\bwanna\b", "want to"), (r"\bgonna\b", "going to"),
    (r"\bimma\b", "i will"), (r"\bgotta\b", "have to"), (r"\bcan not\b", "cannot"),
    (r"\b(i|you|we) (am|are) going to\b", r"\1 will"), (r"\b(i|you|we) shall\b", r"\1 will"),
    (r"\bok(ay)?\b", "okay"),
]

_KNOWN_WORDS = _words("""
a an the i you we me my mine your yours us our it its them they that this those these there
here is are am be been was were will would can could should shall may might must do does did
done not no never and or but then so also plus to of in on onto into at by for from with
without over through via up down left right top bottom upper lower middle between near next
close beside behind front way out aside away please now just only all every each always
again more less one two three first second other rest else thing things let leave take make
keep use want like prefer rather love hate good great better best job care charge go get got
put place set give hand pass bring carry move step stand wait stop start cook serve deliver
grab pick fetch drop load add throw handle manage focus cover what where who why how which
when yes yeah okay hi hello hey thanks thank sure fine cool nice well sorry sir team mate
kitchen soup pot pots dish dishes plate plates bowl bowls onion onions tomato tomatoes
counter counters window serving cooking picking putting getting taking passing handing
moving fast slow quick quickly hurry time once some any both too very really still while if
as than about around toward towards since after before until later soon stay hold play game
score order orders
""")

_FUZZY_TARGETS: tuple[str, ...] = (
    "onion", "onions", "tomato", "tomatoes", "dishes", "plates", "bowls", "counter", "counters",
    "serve", "serving", "deliver", "cooking", "handle", "prefer", "please", "position",
    "between", "dispenser", "window", "aside", "blocking", "thanks", "hello", "ingredients",
)
"""Words worth correcting a typo to; everything else is left as typed."""

_WORK_FOR = (r"(^|[,;.] |\band )(the )?(onions|tomatoes|dishes|plates|cooking|serving|soups"
             r"|serve|cook) (to|for)")
"""The start of "onions to me" / "dishes for you" in a who-does-what list."""

_PHRASES: list[tuple[str, str]] = [
    # before "now" is folded: "from now on" is a habit
    ((r"\bfrom now on\b|\bfrom here on( out)?\b|\bgoing forward\b|\bfor the rest of the game\b"
     r"|\bevery time\b|\beach time\b|\ball the time\b|\bin general\b|\bfor the whole game\b"),
     "always"),
    (r"\bwhenever\b|\busually\b|\bnormally\b|\bfrom then on\b", "always"),
    ((r"\bright now\b|\bat once\b|\bright away\b|\bstraight away\b|\basap\b|\bimmediately\b"
     r"|\breal quick\b|\bquickly\b|\bquick\b|\bhurry( up)?\b|\bthis time\b|\bfor now\b"
     r"|\bthis once\b|\bjust once\b"), "now"),
    # making way
    ((r"\b((get|move|go|step|keep|stay|please) )?out of (my|the|our) (way|path|road)\b|\bin (my|the) (way|path)\b"
     r"|\bstep (aside|back|away)\b|\bstand (aside|back)\b|\bmove (aside|over|away|out)\b"
     r"|\bback (off|up|away)\b|\bmake (room|way|space)\b|\bclear (the way|off|out)\b"
     r"|\bgo away\b|\bscoot( over)?\b|\blet me (pass|through|by|in|get by|go by|get past)\b"
     r"|\b(you are )?blocking( me| my| the)?\b|\byou block\b|\bmove it\b|\bget lost\b"),
     " makeway "),
    # stations
    ((r"\b(serving|delivery|service|serve|deliver)\s+(window|station|area|counter|spot|hatch"
     r"|table|place|zone|point)s?\b"), "window"),
    (r"\bonions? (dispenser|box|crate|bin|pile|stack|station|supply|source|basket)(e?s)?\b",
     "onionbox"),
    (r"\btomato(e?s)? (dispenser|box|crate|bin|pile|stack|station|supply|source|basket)(e?s)?\b",
     "tomatobox"),
    ((r"\b(dish|dishes|plate|plates|bowl|bowls) (dispenser|box|crate|rack|pile|stack|station"
     r"|supply|source|shelf)(e?s)?\b"), "dishbox"),
    (r"\bstoves?\b|\bovens?\b|\bcookers?\b|\bkettles?\b|\bcauldrons?\b", "pot"),
    # verbs
    (r"\bhand\s*-?\s*offs?\b|\bhand\s*-?\s*overs?\b", "handoff"),
    (r"\bpick (\w+ )?up\b", r"pick \1"), (r"\b(put|set|place|lay) (it |them |that |this )?down\b",
                                          r"drop \2"),
    (r"\b(turn|switch|fire) (\w+ )?(on|up)\b", r"start \2"),
    (r"\bplate (the |a |that |this |up )?soups?\b|\bplate (it|up)\b", "plating soup"),
    (r"\b(i|you|will|to|can|should|and|then|must|please|canyou|we) plate\b(?! (of|for)\b)",
     r"\1 plating"),
    ((r"\btake care of\b|\bin charge of\b|\bresponsible for\b|\bdeal with\b|\blook after\b"
     r"|\bfocus on\b|\bconcentrate on\b|\bstick to\b|\bwork on\b|\bown\b|\bhandle all\b"),
     "handle"),
    (r"\b(good|great|better|best|fast|quick|skilled|expert|pro|decent) (at|with)\b",
     "skilled at"),
    # who
    ((r"\bi (would like|want|need|would prefer|prefer|would rather|wish|would love)( it)?"
     r"( if| that)? you( to)?\b"), "you"),
    (r"\b(can|could|would|will) you( please)?( kindly)?( mind)?\b", "canyou"),
    (r"\bplease you\b", "canyou"),
    (r"\b(can|could|may|shall) i\b", "i will"),
    ((r"\bi (want|need|would like|could use)( to have| to get)? (?=(a|an|one|some|the|more|another)"
     r"? ?(onions?|tomato(e?s)?|dish(es)?|plates?|bowls?|soups?)\b)"), "bring me "),
    (r"\bleave (.{1,40}?) (up )?(to|with) me\b", r"i will handle \1"),
    (r"\bleave (.{1,40}?) (up )?(to|with) you\b", r"you will handle \1"),
    (r"\bmy (job|task|thing|responsibility|department)\b|\bmine\b|\bon me\b", "ihandle"),
    (r"\byour (job|task|thing|responsibility|department)\b|\byours\b|\bon you\b",
     "youhandle"),
    (r"\blet me\b", "i will"),
    # "onions to me, dishes for you": a who-does-what list
    (_WORK_FOR + r" me\b", r"\1i will handle \3"),
    (_WORK_FOR + r" you\b", r"\1you will handle \3"),
    # the whole or the rest
    ((r"\b(everything|anything) else\b|\b(all )?the rest\b|\ball else\b|\bthe others\b"
     r"|\bother (stuff|tasks|things|jobs)\b|\b(the )?remaining( tasks| stuff)?\b"), "therest"),
    (r"\beverything\b|\ball of it\b|\ball (the )?(tasks|jobs|work|steps)\b|\bthe whole thing\b",
     "everything"),
    # places spoken about the chefs
    ((r"\bbetween (us|you and me|me and you|the two of us|both of us)\b|\bin between\b"
     r"|\bin the middle\b|\bhalfway\b|\b(the )?middle( one)?\b|\bthe center\b"), " betweenus "),
    ((r"\b(near|next to|by|close to|beside|closest to|nearest to|nearest|closest) me\b"
     r"|\b(on )?my side\b|\bover here\b|\bhere\b"), " nearme "),
    ((r"\b(near|next to|by|close to|beside|closest to|nearest to|nearest|closest) you\b"
     r"|\b(on )?your side\b"), " nearyou "),
    (r"\bover there\b", "there"),
]

_CORRECTIONS = re.compile(r"\b(actually|no wait|wait no|scratch that|i mean|on second thought"
                          r"|correction|no no|sorry i meant)\b")

_NUMBER_WORDS = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
                 "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12,
                 "thirteen": 13, "fourteen": 14, "fifteen": 15, "sixteen": 16,
                 "seventeen": 17, "eighteen": 18, "nineteen": 19, "twenty": 20}

# -- 2. places --------------------------------------------------------------

_SIDES = r"left|right|top|bottom|upper|lower|leftmost|rightmost|topmost|bottommost"
_STATION_NOUNS = r"pots?|window|onionbox|tomatobox|dishbox|dispensers?"
_ITEM_AS_PLACE = r"onions?|tomato(?:e?s)?|dish(?:es)?|plates?|bowls?"
_NEAR_RELS = (r"right next to|next to|nearest to|closest to|close to|near|by|beside|besides"
              r"|in front of|around|alongside|nearest|closest")
_AT_RELS = r"at|from|on|in|into|to|towards|toward|onto|over|via|through|across|using|use"
_TO_RELS = frozenset({"to", "into", "towards", "toward", "onto"})
_VIA_RELS = frozenset({"over", "via", "through", "across", "using", "use"})
_COUNTER_NOUN = r"counters?|spot|table|place|space|surface|tile"
_ID_KEYWORDS = (r"counters?|positions?|pos|spots?|tiles?|stations?|pots?|dispensers?|window"
                r"|ids?|numbers?|squares?|locations?|places?|onionbox|dishbox|tomatobox")
_CELL_KEYWORDS = r"counters?|pots?|positions?|spots?|cells?|tiles?|squares?|locations?|places?"

_PLACE_PATTERNS: list[tuple[str, re.Pattern[str]]] = [
    ("cell", re.compile(rf"(?:\b(?P<kw>{_CELL_KEYWORDS})\s+)?(?:(?:at|to|on)\s+)?"
                        r"\(\s*(?P<x>\d+)\s*,?\s*(?P<y>\d+)\s*\)")),
    ("id", re.compile(rf"(?:\b(?P<kw>{_ID_KEYWORDS})\s*(?:#|number|no)?\s*|#\s*)"
                      r"(?P<n>\d+)\b(?!\s*,\s*\d)")),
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

_STATION_TILES: dict[str, str] = {
    "pot": "P", "pots": "P", "window": "S", "onionbox": "O", "tomatobox": "T", "dishbox": "D",
    "dispenser": "OTD", "dispensers": "OTD", "onion": "O", "onions": "O", "tomato": "T",
    "tomatoes": "T", "tomatos": "T", "dish": "D", "dishes": "D", "plate": "D", "plates": "D",
    "bowl": "D", "bowls": "D",
}
_KEYWORD_TILES: dict[str, str] = {
    "counter": "X", "counters": "X", "pot": "P", "pots": "P", "window": "S",
    "dispenser": "OTD", "dispensers": "OTD", "onionbox": "O", "tomatobox": "T",
    "dishbox": "D", "station": "PSOTD", "stations": "PSOTD",
}
_TILE_WORD = {"X": "counter", "P": "pot", "S": "serving window", "O": "onion dispenser",
              "T": "tomato dispenser", "D": "dish dispenser"}

# -- 3. clauses -------------------------------------------------------------

ITEM_WORDS: dict[str, ItemName] = {
    "onion": "onion", "onions": "onion", "tomato": "tomato", "tomatoes": "tomato",
    "tomatos": "tomato", "dish": "dish", "dishes": "dish", "plate": "dish", "plates": "dish",
    "bowl": "dish", "bowls": "dish", "soup": "soup", "soups": "soup", "order": "soup",
    "orders": "soup", "meal": "soup", "meals": "soup",
}
_PLURAL_ITEM_WORDS = frozenset({"onions", "tomatoes", "tomatos", "dishes", "plates", "bowls",
                                "soups", "orders", "meals"})
_INGREDIENT_WORDS = frozenset({"ingredient", "ingredients", "veggies", "vegetables", "veg"})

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
_SPECIFIC_ACTIONS = frozenset({"get", "put", "bring", "cook", "serve", "plate"})

_NEGATIONS = frozenset({"not", "never", "no", "hate", "dislike", "bad", "terrible", "slow",
                        "suck", "cannot", "nobody", "worse", "awful"})
_PRONOUNS = frozenset({"it", "them", "those", "these", "that", "this", "they"})
_SINGULAR_MARKS = frozenset({"a", "an", "1", "another", "single", "that", "this", "the"})
_GREETINGS = _words("""
hi hello hey yo hiya howdy greetings thanks thank you cheers good job nice great well done
okay cool awesome lol haha sorry bye morning evening afternoon sure yes yeah yep no nope
fine alright right wow oops hmm um uh ah oh please team buddy mate robot partner friend
there again amazing perfect excellent love it how are doing going
""")
_WH_WORDS = frozenset({"what", "where", "who", "why", "how", "which", "when", "whats"})
_SUGGESTIONS = re.compile(r"^(how about|what about|what if|why not|maybe|perhaps|i think|"
                          r"i suggest|suggestion|idea)\b\s*")
_DIRECTIONS = {"left": "left", "right": "right", "up": "up", "down": "down", "north": "up",
               "south": "down", "east": "right", "west": "left", "upward": "up",
               "downward": "down", "upwards": "up", "downwards": "down"}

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
_WHO_ANSWERS: dict[str, Chef] = {
    "me": "human", "i": "human", "i will": "human", "i do": "human", "myself": "human",
    "ihandle": "human", "i will do it": "human", "i will handle": "human",
    "i will do them": "human", "let me": "human",
    "you": "robot", "you do": "robot", "yourself": "robot", "robot": "robot",
    "the robot": "robot", "you will": "robot", "youhandle": "robot", "you do it": "robot",
    "you will do it": "robot", "you do them": "robot", "canyou": "robot",
}
_FILLER = frozenset({"please", "the", "a", "an", "it", "is", "type", "option", "number",
                     "okay", "uh", "um", "well", "so", "i", "mean", "would", "say", "go",
                     "with", "for", "just", "thanks"})


# ============================================================ the model ====

@dataclass
class _Mention:
    """A place phrase found in the message, before and after resolution."""

    kind: str
    """cell, id, near, at, between, nearme, nearyou, there, counter."""
    text: str
    keyword: str | None = None
    cell: Cell | None = None
    pid: int | None = None
    station: str | None = None
    side: str | None = None
    relation: str | None = None
    # resolution
    tile: str | None = None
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
        return self.tile == "X" or self.floor is not None

    @property
    def kw_tiles(self) -> str:
        """Tile letters the keyword before an id or cell allows ("counter 7": X)."""
        return _KEYWORD_TILES.get(self.keyword or "", "")

    @property
    def station_like(self) -> bool:
        return self.kind == "at" or (self.tile is not None and self.tile != "X")


@dataclass
class _Clause:
    """One clause of the message: who does what with which items where."""

    tokens: list[str]
    subject: Chef | Literal["we"] | None = None
    explicit: bool = False
    """The subject was named ("I", "you"); False for imperatives and "can you" requests."""
    negated: bool = False
    actions: list[ActionName] = field(default_factory=list)
    items: list[ItemName] = field(default_factory=list)
    plural: bool = False
    singular: bool = False
    stations: list[str] = field(default_factory=list)
    places: list[int] = field(default_factory=list)
    to_me: bool = False
    to_you: bool = False
    urgent: bool = False
    habit: bool = False
    everything: bool = False
    rest: bool = False
    skill: bool = False
    pronoun: bool = False
    direction: str | None = None
    steps: int = 1
    ingredients: bool = False
    count: int | None = 1
    """"2 onions": 2; "fill the pot": None (as many as fit)."""

    @property
    def content(self) -> bool:
        """Whether the clause names any work at all."""
        return bool(self.items or set(self.actions) & _SPECIFIC_ACTIONS or self.stations
                    or self.everything or self.rest or self.ingredients)


@dataclass
class _Ctx:
    """The kitchen a message is read in."""

    layout: Layout
    state: KitchenState | None
    robot: int
    costs: CostTable

    @property
    def human(self) -> int:
        return 1 - self.robot

    def cell_of(self, who: Chef) -> Cell:
        index = self.robot if who == "robot" else self.human
        if self.state is not None:
            return self.state.chefs[index].cell
        return self.layout.starts[index]

    def held(self, who: Chef) -> str | None:
        if self.state is None:
            return None
        index = self.robot if who == "robot" else self.human
        return item_name(self.state.chefs[index].held)

    def occupied(self, pid: int) -> bool:
        """Whether something lies on the position (counters only hold one item)."""
        if self.state is None:
            return False
        return self.layout.positions[pid].cell in self.state.objects

    def reach(self, who: Chef, pid: int) -> int | None:
        return self.costs.cell_cost(self.cell_of(who), pid)

    def both_reach(self, pid: int) -> bool:
        return self.reach("robot", pid) is not None and self.reach("human", pid) is not None


# ========================================================== 1. normalize ====

def _osa(a: str, b: str, limit: int) -> int:
    """Optimal string alignment distance (edits and adjacent swaps), capped at limit + 1."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        prev2, prev = prev, cur
    return prev[-1]


def correct_typo(word: str) -> str:
    """The vocabulary word a typo most likely meant ("onoin" -> "onion"), or the word itself.

    Only words of four letters or more that are not ordinary words are touched,
    and only towards the few words the robot must not miss; one edit (two for
    long words) is allowed and the best candidate must be unique.
    """
    if len(word) < 4 or lemma(word) != word or word in _KNOWN_WORDS or word in ITEM_WORDS \
            or word in ACTION_WORDS:
        return word
    limit = 1 if len(word) < 8 else 2
    scored = sorted((_osa(word, t, limit), t) for t in _FUZZY_TARGETS)
    best, target = scored[0]
    if best > limit:
        return word
    if len(scored) > 1 and scored[1][0] == best and not _same_stem(scored[1][1], target):
        return word
    return target


def lemma(word: str) -> str:
    """The table form of an inflected verb or noun ("places" -> "place", "grabbed" -> "grab")."""
    if word in ACTION_WORDS or word in ITEM_WORDS or word in _KNOWN_WORDS:
        return word
    for suffix, repl in (("ies", "y"), ("es", ""), ("s", ""), ("ed", ""), ("ed", "e"),
                         ("ing", ""), ("ing", "e")):
        if word.endswith(suffix) and len(word) > len(suffix) + 2:
            stem = word[: -len(suffix)] + repl
            if stem in ACTION_WORDS or stem in _KNOWN_WORDS:
                return stem
            if len(stem) > 2 and stem[-1] == stem[-2] and stem[:-1] in ACTION_WORDS:
                return stem[:-1]  # "grabbed" -> "grabb" -> "grab"
    return word


def _same_stem(a: str, b: str) -> bool:
    return a.rstrip("s").rstrip("e") == b.rstrip("s").rstrip("e")


def normalize(message: str) -> str:
    """Lowercase, contractions expanded, typos fixed, phrases folded; tokens joined by spaces."""
    text = _APOSTROPHES.sub("'", message.lower())
    for pattern, repl in _CONTRACTIONS:
        text = re.sub(pattern, repl, text)
    text = re.sub(r"\s*(->|=>|\u2192)\s*", " to ", text)
    text = re.sub(r"[:\u2013\u2014]|\s-\s", ",", text)
    tokens = re.findall(r"\d+|[a-z]+|[(),#;.!?&]", text)
    tokens = [lemma(correct_typo(t)) if t.isalpha() else t for t in tokens]
    text = " ".join(tokens)
    text = re.sub(r"\s*&\s*", " and ", text)
    for pattern, repl in _SLANG + _PHRASES:
        text = re.sub(pattern, repl, text)
    text = _number_words(text)
    return re.sub(r"\s+", " ", text).strip()


def _number_words(text: str) -> str:
    """Spelled-out numbers where they name an id or a step count ("counter seven")."""
    words = "|".join(_NUMBER_WORDS)
    text = re.sub(rf"\b({_ID_KEYWORDS})\s+(?:number\s+)?({words})\b",
                  lambda m: f"{m.group(1)} {_NUMBER_WORDS[m.group(2)]}", text)
    text = re.sub(r"\b(two|three|four|five)\s+(more\s+)?(onions|tomatoes|tomatos|dishes|plates"
                  r"|bowls|soups)\b", lambda m: f"{_NUMBER_WORDS[m.group(1)]} {m.group(3)}", text)
    text = re.sub(rf"\b({words})\s+(steps?|cells?|squares?|tiles?|spaces?)\b",
                  lambda m: f"{_NUMBER_WORDS[m.group(1)]} {m.group(2)}", text)
    return re.sub(rf"\(\s*({words})\s*,\s*({words})\s*\)",
                  lambda m: f"( {_NUMBER_WORDS[m.group(1)]} , {_NUMBER_WORDS[m.group(2)]} )",
                  text)


def _apply_corrections(text: str) -> str:
    """Keep what follows the last self-correction ("I'll do onions, actually you do them")."""
    parts = _CORRECTIONS.split(text)
    if len(parts) > 1:
        tail = parts[-1].strip(" ,.;!?")
        if tail:
            return tail
    return text


# =========================================================== 2. places ====

def _extract_places(text: str) -> tuple[str, list[_Mention]]:
    """Replace every place phrase by ``@k``; return the text and the mentions."""
    mentions: list[_Mention] = []
    for kind, pattern in _PLACE_PATTERNS:
        def repl(m: re.Match[str], kind: str = kind) -> str:
            g = m.groupdict()
            mention = _Mention(kind=kind, text=m.group(0).strip(), keyword=g.get("kw"))
            if kind == "cell":
                mention.cell = (int(g["x"]), int(g["y"]))
            elif kind == "id":
                mention.pid = int(g["n"])
            elif kind in ("near", "at"):
                mention.relation = g.get("rel")
                mention.station = _STATION_TILES.get(g["st"], "")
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


def station_positions(layout: Layout, tiles: str, side: str | None = None) -> list[int]:
    """Ids of the stations of these tile kinds, narrowed by a side word."""
    ids = [p.id for p in layout.positions if p.tile.value in tiles]
    return _pick_side(ids, side, layout)


def _resolve(m: _Mention, ctx: _Ctx) -> None:
    """Check a cell or id against the layout: the position there, a floor cell, or an error."""
    layout = ctx.layout
    if m.kind == "cell" and m.cell is not None:
        if not layout.in_bounds(m.cell):
            m.error = (f"There is no cell {m.cell} in this kitchen (it is {layout.width} wide "
                       f"and {layout.height} high)")
        elif m.cell in layout.position_at:
            pos = layout.position_at[m.cell]
            m.pid, m.tile = pos.id, pos.tile.value
        elif layout.is_free(m.cell):
            m.floor = m.cell
        else:
            m.error = f"{m.cell} is a wall"
    elif m.kind == "id" and m.pid is not None:
        if not 0 <= m.pid < len(layout.positions):
            m.error = (f"There is no position {m.pid} (ids run from 0 to "
                       f"{len(layout.positions) - 1})")
            return
        m.tile = layout.positions[m.pid].tile.value
    if m.kw_tiles and m.tile and m.tile not in m.kw_tiles and not m.error:
        m.error = (f"Position {m.pid} is a {_TILE_WORD[m.tile]}, not a "
                   f"{_TILE_WORD[m.kw_tiles[0]]}")


def nearest_counter(ctx: _Ctx, anchor: list[int] | None = None, near: Cell | None = None,
                    who_near: tuple[Chef, ...] = (), both: bool = True,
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
    for p in layout.positions:
        if p.tile.value != "X" or p.id in exclude or ctx.occupied(p.id):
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


def _counter_for(m: _Mention, ctx: _Ctx) -> tuple[int | None, str | None, str | None]:
    """The counter a mention stands for: (id or None for "you choose", a note, a problem)."""
    if m.error:
        return None, None, m.error
    if m.kind in ("cell", "id"):
        if m.tile == "X":
            if not ctx.both_reach(m.pid):  # type: ignore[arg-type]
                return None, None, (f"Counter {m.pid} at {_cell(ctx, m.pid)} is out of reach " \
                                   f"for {_who_cannot(ctx, m.pid)}")  # type: ignore[arg-type]
            if ctx.occupied(m.pid):  # type: ignore[arg-type]
                return m.pid, f"counter {m.pid} has something on it", None
            return m.pid, None, None
        if m.floor is not None:
            pid = nearest_counter(ctx, near=m.floor)
            if pid is None:
                return None, None, f"There is no counter both of us can reach near {m.floor}"
            return pid, f"{m.floor} is floor, so I'll use counter {pid} at {_cell(ctx, pid)}", None
        return None, None, (f"Position {m.pid} is a {_TILE_WORD.get(m.tile or '', 'station')}, "
                            "not a counter")
    if m.kind == "near":
        anchor = station_positions(ctx.layout, m.station or "", m.side)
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


def _who_cannot(ctx: _Ctx, pid: int) -> str:
    robot, human = ctx.reach("robot", pid) is None, ctx.reach("human", pid) is None
    return "both of us" if robot and human else "me" if robot else "you"


def _cell(ctx: _Ctx, pid: int | None) -> str:
    if pid is None:
        return "?"
    p = ctx.layout.positions[pid]
    return f"({p.x}, {p.y})"


# ========================================================== 3. clauses ====

_SPLIT = re.compile(r"\s*(?:[,;.!?]|\band\b|\bbut\b|\bthen\b|\bwhile\b|\bso\b|\bplus\b"
                    r"|\balso\b|\bwhereas\b)\s*")
_SUBJECT_START = re.compile(r"^(?:(?:okay|please|and|so|then|now|maybe)\s+)*"
                            r"(i|you|we|canyou|let|robot|ihandle|youhandle|human)\b")


def _clauses(text: str, mentions: list[_Mention], ctx: _Ctx) -> list[_Clause]:
    """Split into clauses at punctuation and conjunctions that start a new subject."""
    pieces = [p for p in _SPLIT.split(text) if p and p.strip()]
    merged: list[str] = []
    for piece in pieces:
        words = piece.split()
        own_subject = _SUBJECT_START.match(piece) or {"i", "ihandle", "youhandle"} & set(words)
        if merged and not own_subject:
            merged[-1] += " " + piece
        else:
            merged.append(piece)
    clauses = [_parse_clause(m.split(), mentions, ctx) for m in merged]
    # pronouns ("put them in the pot") and bare subjects take the items of the clause before
    for prev, cur in pairwise(clauses):
        if not cur.items and (cur.pronoun or not cur.content) and prev.items:
            cur.items = list(prev.items)
            cur.plural = cur.plural or prev.plural
    return [c for c in clauses if c.tokens]


def _parse_clause(tokens: list[str], mentions: list[_Mention], ctx: _Ctx) -> _Clause:
    c = _Clause(tokens=tokens)
    verb_seen = False
    prev = ""
    for i, tok in enumerate(tokens):
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        if tok.startswith("@"):
            c.places.append(int(tok[1:]))
        elif tok in ("i", "ihandle") and c.subject is None:
            c.subject, c.explicit = "human", True
        elif tok == "youhandle" and c.subject is None:
            c.subject, c.explicit = "robot", True
        elif tok == "canyou" and c.subject is None:
            c.subject, c.explicit = "robot", False
        elif tok == "you":
            if verb_seen or prev in ("to", "for", "with", "give", "pass", "hand", "bring",
                                     "send", "show", "tell", "let", "help", "than"):
                c.to_you = True
            elif c.subject is None:
                c.subject, c.explicit = "robot", True
        elif tok in ("we", "us", "someone", "somebody", "anyone", "anybody", "who", "both") \
                and c.subject is None and not verb_seen:
            c.subject, c.explicit = "we", True
        elif tok in ("robot", "bot") and c.subject is None and not verb_seen:
            c.subject, c.explicit = "robot", True
        elif tok == "human" and c.subject is None and not verb_seen:
            c.subject, c.explicit = "human", True
        elif tok == "me":
            c.to_me = True
        elif tok in ITEM_WORDS:
            c.items.append(ITEM_WORDS[tok])
            if prev.isdigit() and prev != "1":
                c.count = max(1, min(int(prev), 3))
            if tok in _PLURAL_ITEM_WORDS:
                c.plural = True
            elif prev in _SINGULAR_MARKS or prev.isdigit() and prev == "1":
                c.singular = True
        elif tok in _INGREDIENT_WORDS:
            c.ingredients = True
            c.plural = c.plural or tok.endswith("s")
        elif tok in _STATION_TILES and tok not in ITEM_WORDS:
            c.stations.append(_STATION_TILES[tok])
        elif tok in ACTION_WORDS:
            action = ACTION_WORDS[tok]
            if tok == "skilled":
                c.skill = True
            if tok in ("fill", "filling"):
                c.count = None
            if tok == "take" and ("to" in tokens[i + 1:] or any(
                    t.startswith("@") and mentions[int(t[1:])].relation in _TO_RELS
                    for t in tokens[i + 1:])):
                action = "bring"
            if tok == "start" and nxt in ("with", "by", "from"):
                action = "do"
            if tok == "leave" and not any(t.startswith("@") or t in ("it", "them")
                                          for t in tokens[i + 1:]):
                action = "do"
            if tok in ("like", "love", "enjoy") and c.subject is None:
                continue
            if action not in c.actions:
                c.actions.append(action)
            if action not in ("do", "wait"):
                verb_seen = True
        elif tok == "makeway":
            c.actions = [a for a in c.actions if a != "get"] + ["move"]
            verb_seen = True
        elif tok in _NEGATIONS:
            c.negated = True
        elif tok in _PRONOUNS:
            c.pronoun = True
        elif tok == "now" or tok == "first":
            c.urgent = True
        elif tok in ("always", "keep", "continue", "every", "each"):
            c.habit = True
        elif tok == "everything" or tok == "all" and not (set(tokens[i + 1:i + 3]) & set(ITEM_WORDS)):
            c.everything = True
        elif tok == "therest":
            c.rest = True
        elif tok in _DIRECTIONS and c.direction is None:
            c.direction = _DIRECTIONS[tok]
        elif tok.isdigit() and nxt.startswith(("step", "cell", "square", "tile", "space")) or tok.isdigit() and c.direction is not None and prev in _DIRECTIONS:
            c.steps = max(1, min(int(tok), 10))
        prev = tok
    if "move" in c.actions and (c.items or c.ingredients) and not c.direction:
        c.actions = [a for a in c.actions if a != "move"] + ["bring"]
    if "move" in c.actions and set(c.actions) & (_SPECIFIC_ACTIONS | {"pass"}):
        c.actions.remove("move")  # "go get an onion": the going is part of the getting
    if "wait" in c.actions and (c.places or c.stations) and not c.items:
        c.actions = [a if a != "wait" else "move" for a in c.actions]  # "stay near the pot"
    if "wait" in c.actions and (set(c.actions) - {"wait", "do"} or c.items):
        c.actions.remove("wait")  # "stop taking onions" is about the onions
        if {"stop", "quit", "freeze"} & set(tokens):
            c.negated = True
    if c.ingredients:
        c.items += [i for i in _ingredients(ctx) if i not in c.items]  # type: ignore[misc]
    c.items = list(dict.fromkeys(c.items))
    if c.count != 1 and not c.habit:
        c.plural = False  # "put 2 onions in the pot": a quantity, not "onions in general"
    if c.plural:
        c.singular = False
    return c


def _ingredients(ctx: _Ctx) -> list[str]:
    order = ctx.layout.orders[0] if ctx.layout.orders else None
    if order is not None:
        return list(dict.fromkeys(order.ingredients))
    return sorted(ctx.layout.ingredients_available)


# ========================================================= 4. decide ======

def describe_work(items: list[str], actions: list[str], stations: list[str] = (),
                  everything: bool = False, rest: bool = False) -> str:
    """A short phrase for the work meant: "get onions", "cook", "serve", "handle dishes"."""
    if everything:
        return "do everything"
    if rest:
        return "do the rest"
    acts = [a for a in actions if a in _SPECIFIC_ACTIONS]
    item_acts = [a for a in acts if a in ("get", "put", "bring")]
    other = [a for a in ("cook", "plate", "serve") if a in acts]
    redundant = ({"soup"} if {"serve", "plate"} & set(other) else set()) | \
        ({"onion", "tomato"} if "cook" in other else set())
    parts: list[str] = []
    if item_acts:
        verbs = " and ".join({"get": "get", "put": "put", "bring": "carry"}[a] for a in item_acts)
        what = _plural_items(items) or "things"
        into_pot = item_acts == ["put"] and items and set(items) <= {"onion", "tomato"}
        parts.append(f"{verbs} {what}" + (" in the pot" if into_pot else ""))
    elif [i for i in items if i not in redundant]:
        parts.append("take care of the " + _plural_items([i for i in items
                                                          if i not in redundant]))
    parts += [{"cook": "cook", "plate": "plate the soup", "serve": "serve"}[a] for a in other]
    if parts:
        return " and ".join(parts)
    names = {"P": "the pot", "S": "serving", "D": "the dishes", "O": "the onions",
             "T": "the tomatoes", "OTD": "the dispensers"}
    return "take care of " + " and ".join(names.get(s, s) for s in dict.fromkeys(stations))


def understand(message: str, layout: Layout, state: KitchenState | None = None,
               robot: int | None = None, previous: str | None = None,
               query_type: int | None = None) -> Understanding:
    """Read one chat message from the human.

    `previous` is the earlier message the robot asked about: an answer like
    "1", "preference", "do it now", "me" or "counter 7" then settles that
    message. `query_type`, when given, forces the type (an LLM or an earlier
    answer already classified the message) and only the entities are read.
    """
    ctx = _Ctx(layout, state, layout.robot if robot is None else robot, cost_table(layout))
    if previous:
        answered = _answer_to_question(message, previous, ctx)
        if answered is not None:
            return answered
    result = _understand(message, ctx, forced=query_type)
    if previous and result.query_type == 0 and query_type is None:
        combined = _understand(f"{previous}, {message}", ctx, forced=None)
        if combined.query_type != 0:
            return combined
    return result


def classify(message: str, situation: Situation, previous: str | None = None) -> Classification:
    """HRT-ML's query type of a message (0 with a clarifying question when unsure).

    `previous` is the earlier unclear message when this one answers the robot's
    question; without it, it is taken from `situation.history` (see
    `previous_unclear`). `situation.query_type` is not used: this decides it.
    """
    if previous is None:
        previous = previous_unclear(situation.history, message)
    u = understand(message, situation.layout, situation.state, situation.robot,
                   previous=previous)
    return Classification(query_type=u.query_type, question=u.question)


def previous_unclear(history: list[str], message: str = "") -> str | None:
    """The human message the robot last asked about, if the robot's last line was a question.

    History lines may carry a speaker prefix ("human: ...", "robot: ..."); without
    prefixes they are taken to alternate, the last one the robot's. A last line
    equal to `message` is the message itself and is skipped.
    """
    lines = [h.strip() for h in history if h and h.strip()]
    if lines and _strip_speaker(lines[-1])[1] == message.strip():
        lines = lines[:-1]
    if len(lines) < 2:
        return None
    speaker, last = _strip_speaker(lines[-1])
    if speaker == "human" or not last.endswith("?"):
        return None
    for line in reversed(lines[:-1]):
        who, text = _strip_speaker(line)
        if who in ("human", None):
            return text
    return None


def _strip_speaker(line: str) -> tuple[str | None, str]:
    m = re.match(r"^\s*(human|user|you|me|player|robot|assistant|ai|bot|chef)\s*:\s*(.*)$",
                 line, re.IGNORECASE | re.DOTALL)
    if not m:
        return None, line.strip()
    who = m.group(1).lower()
    return ("human" if who in ("human", "user", "you", "me", "player") else "robot",
            m.group(2).strip())


def _answer_to_question(message: str, previous: str, ctx: _Ctx) -> Understanding | None:
    """A short answer to "which type?" or "who?": apply it to the earlier message."""
    text = normalize(message)
    words = [w for w in re.findall(r"[a-z0-9]+", text) if w not in _FILLER or w == "i"]
    short = " ".join(words)
    for qtype, answers in TYPE_ANSWERS.items():
        if short in answers or text.strip(" .!?") in answers:
            return _understand(previous, ctx, forced=qtype)
    who = _WHO_ANSWERS.get(short) or _WHO_ANSWERS.get(text.strip(" .!?"))
    if who is not None:
        return _understand(previous, ctx, forced=None, who=who)
    return None


def _understand(message: str, ctx: _Ctx, forced: int | None,
                who: Chef | None = None) -> Understanding:
    text = _apply_corrections(normalize(message))
    text = _SUGGESTIONS.sub("", text)
    text, mentions = _extract_places(text)
    for m in mentions:
        _resolve(m, ctx)
    clauses = _clauses(text, mentions, ctx)
    if who is not None:
        for c in clauses:
            if c.subject in (None, "we"):
                c.subject, c.explicit = who, True
    u = _decide(message, text, clauses, mentions, ctx, forced)
    named = [m.pid for m in mentions if m.pid is not None and not m.error]
    resolved = u.counters + ([u.counter] if u.counter is not None else []) + u.targets
    u.positions = list(dict.fromkeys(named + resolved))
    return u


def _unclear(message: str, question: str, **entities) -> Understanding:
    return Understanding(message=message, query_type=0, intent=Intent.UNCLEAR,
                         question=question[:200], **entities)


def _all_items(clauses: list[_Clause]) -> list[ItemName]:
    return list(dict.fromkeys(i for c in clauses for i in c.items))


def _all_actions(clauses: list[_Clause]) -> list[ActionName]:
    return list(dict.fromkeys(a for c in clauses for a in c.actions))


def _decide(message: str, text: str, clauses: list[_Clause], mentions: list[_Mention],
            ctx: _Ctx, forced: int | None) -> Understanding:
    """Choose the query type and collect its entities (see the module docstring)."""
    base = {"items": _all_items(clauses), "actions": _all_actions(clauses),
            "who": next((c.subject for c in clauses if c.subject in ("robot", "human")), None)}
    tokens = text.split()
    if not tokens:
        return _unclear(message, "I didn't catch that. " + GENERIC_QUESTION, **base)
    if forced is None:
        early = _smalltalk(message, text, tokens, clauses)
        if early is not None:
            return _unclear(message, early, **base)
    readers = {
        1: [_read_handoff],
        2: [_read_preference],
        3: [_read_move, _read_temporary],
    }
    order = readers.get(forced, [_read_move, _read_handoff, _read_temporary,  # type: ignore[arg-type]
                                 _read_preference])
    for reader in order:
        found = reader(message, clauses, mentions, ctx, forced is not None)
        if isinstance(found, Understanding):
            for key, value in base.items():
                if not getattr(found, key):
                    setattr(found, key, value)
            if forced is not None and found.query_type != 0:
                found.query_type = forced  # type: ignore[assignment]
            return found
        if isinstance(found, str):
            return _unclear(message, found, **base)
    return _unclear(message, _missing_question(clauses, ctx, forced), **base)


def _smalltalk(message: str, text: str, tokens: list[str],
               clauses: list[_Clause]) -> str | None:
    """A question for greetings, thanks and questions that ask for no change."""
    words = [t for t in tokens if not t.startswith("@") and t not in ",.;!?"]
    content = any(c.content or "move" in c.actions or "pass" in c.actions for c in clauses)
    if words in (["help"], ["help", "me"], ["commands"], ["what", "can", "you", "do"]):
        return ("I can change who does what (\"I'll get the onions\"), pass things over a "
                "counter (\"pass me onions over counter 7\") or act now (\"bring me a dish\").")
    if all(w in _GREETINGS for w in words) and not content:
        if any(w in ("thanks", "thank", "cheers") for w in words):
            return ("You're welcome! Anything to change: who does what, or something I should "
                    "do right now?")
        if any(w in ("hi", "hello", "hey", "yo", "hiya", "howdy", "greetings", "morning")
               for w in words):
            return ("Hi! Do you want to change who does what (say \"I'll get the onions\"), "
                    "or should I do something right now (say \"move out of my way\")?")
        return "Okay! " + GENERIC_QUESTION
    first = words[0] if words else ""
    asks = message.strip().endswith("?") or first in _WH_WORDS
    if asks and (first in _WH_WORDS or first in ("should", "do", "does", "is", "are", "am",
                                                   "shall", "did")):
        return ("I can't answer questions yet, only act on plans. " + GENERIC_QUESTION)
    return None


def _missing_question(clauses: list[_Clause], ctx: _Ctx, forced: int | None) -> str:
    """The clarifying question when no reader found enough: say what was missing."""
    items = _all_items(clauses)
    actions = set(_all_actions(clauses))
    if "wait" in actions:
        return ("I can't hold still on request yet. Should I move out of your way, or go to a "
                "cell like (3, 2)?")
    if any(c.subject == "we" and c.content for c in clauses):
        return f"Who should {describe_work(items, list(actions))}: you or me?"
    if forced == 2 or any(c.subject in ("robot", "human") and c.explicit for c in clauses):
        return "Which tasks do you mean: " + _task_menu(ctx) + "?"
    if items:
        what = describe_work(items, list(actions))
        return f"Do you want to change who will {what}, or should I do it right now?"
    if forced == 3:
        return ("What should I do right now: move out of your way, bring you a dish, or start "
                "the pot?")
    return GENERIC_QUESTION


def _plural_items(items: list[str]) -> str:
    plural = {"onion": "onions", "tomato": "tomatoes", "dish": "dishes", "soup": "soups"}
    return " and ".join(plural.get(i, i) for i in items)


def _task_menu(ctx: _Ctx) -> str:
    names = {"onion": "onions", "tomato": "tomatoes"}
    return ", ".join([names[i] for i in _ingredients(ctx)] + ["dishes", "cooking"]) + \
        " or serving"


# -- readers: each returns an Understanding, a problem (a question) or None --

def _mention_list(c: _Clause, mentions: list[_Mention]) -> list[_Mention]:
    return [mentions[i] for i in c.places]


def _read_move(message: str, clauses: list[_Clause], mentions: list[_Mention], ctx: _Ctx,
               forced: bool) -> Understanding | str | None:
    """3: "move", "get out of my way", "go to (3, 1)", "move left", "go to the pot"."""
    # a clause with a destination ("you're in my way, go left") wins over a plain "move"
    clauses = sorted(clauses, key=lambda c: not (c.places or c.stations or c.direction))
    make_way = Understanding(message=message, query_type=3, intent=Intent.MAKE_WAY,
                             who="robot", actions=["move"])
    for c in clauses:
        if "move" not in c.actions or c.subject not in (None, "robot") or c.negated:
            continue
        if set(c.actions) & (_SPECIFIC_ACTIONS | {"pass"}):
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


def _destination(message: str, c: _Clause, mentions: list[_Mention],
                 ctx: _Ctx) -> Understanding | str | None:
    """The move a clause names: to a place, next to a station, or a few steps one way."""
    robot_cell = ctx.cell_of("robot")
    for m in _mention_list(c, mentions):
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


def _floor_for(m: _Mention, ctx: _Ctx) -> tuple[Cell | None, str | None]:
    """The floor cell a move mention means: the cell itself, or a free cell next to a tile."""
    if m.floor is not None:
        return m.floor, None
    if m.pid is not None:
        cell = _floor_next_to([m.pid], ctx)
        if cell is None:
            return None, f"Nobody can stand next to position {m.pid}. Where should I go?"
        return cell, f"I'll stand next to the {_TILE_WORD[m.tile or 'X']} at {cell}"
    if m.kind in ("near", "at") and m.station:
        cell = _floor_next_to(station_positions(ctx.layout, m.station, m.side), ctx)
        return cell, None
    if m.kind == "nearme":
        return _floor_near_cell(ctx.cell_of("human"), ctx), None
    if m.kind == "between":
        r, h = ctx.cell_of("robot"), ctx.cell_of("human")
        return _floor_near_cell(((r[0] + h[0]) // 2, (r[1] + h[1]) // 2), ctx), None
    return None, None


def _floor_next_to(ids: list[int], ctx: _Ctx) -> Cell | None:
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


def _floor_near_cell(target: Cell, ctx: _Ctx) -> Cell | None:
    """The free cell nearest to a cell (not the human's own cell) that the robot can reach."""
    robot_cell, human_cell = ctx.cell_of("robot"), ctx.cell_of("human")
    options = [c for c in ctx.layout.free_cells if c != human_cell
               and ctx.costs.distance(robot_cell, c) is not None]
    if not options:
        return None
    return min(options, key=lambda c: (abs(c[0] - target[0]) + abs(c[1] - target[1]), c))


def _walk(start: Cell, direction: str, steps: int, ctx: _Ctx) -> Cell | None:
    dx, dy = DIRECTION_OF[direction]
    cell = start
    for _ in range(steps):
        nxt = (cell[0] + dx, cell[1] + dy)
        if not ctx.layout.is_free(nxt) or nxt == ctx.cell_of("human"):
            break
        cell = nxt
    return None if cell == start else cell


def _other(who: Chef) -> Chef:
    return "human" if who == "robot" else "robot"


def _doer(c: _Clause) -> Chef | None:
    """Who does the clause's work: its subject, the robot for an imperative or request."""
    if c.subject in ("robot", "human"):
        return c.subject  # type: ignore[return-value]
    if c.subject is None:
        return "robot"
    return None


def _read_handoff(message: str, clauses: list[_Clause], mentions: list[_Mention], ctx: _Ctx,
                  forced: bool) -> Understanding | str | None:
    """1: an item goes through a counter, one chef putting it there and the other taking it."""
    giver: Chef | None = None
    taker: Chef | None = None
    where: list[_Mention] = []
    items: list[ItemName] = []
    found = False
    for i, c in enumerate(clauses):
        places = _mention_list(c, mentions)
        counters = [m for m in places if m.counter_like]
        passing = "pass" in c.actions or ("use" in c.actions and counters)
        putting = "put" in c.actions and counters
        if not (passing or putting):
            continue
        others = [o for j, o in enumerate(clauses) if j != i
                  and set(o.actions) & _SPECIFIC_ACTIONS and _doer(o) not in (None, _doer(c))]
        one_off = (c.singular or c.urgent) and not c.habit and not others
        doer = _doer(c)
        if passing:
            if c.subject == "we":
                giver, taker = None, None
            elif c.to_me or (doer == "robot" and not c.to_you):
                giver, taker = "robot", "human"
            else:
                giver = doer
                taker = _other(doer) if doer else None
            if one_off and not counters and giver == "robot" and not forced:
                return None  # "hand me a dish": a one-off delivery, read as temporary
        else:
            if one_off and doer == "robot" and not forced:
                return None  # "put an onion on counter 7 now": temporary
            if not (others or c.plural or c.habit or c.to_me or c.to_you or c.pronoun
                    or doer == "human" or forced):
                return None
            giver = doer
            taker = _doer(others[0]) if others else (
                "human" if c.to_me else "robot" if c.to_you else _other(doer) if doer else None)
        where = counters
        via_station = [m for m in places if m.kind == "at" and m.relation in _VIA_RELS]
        if via_station and not counters:
            what = _plural_items(c.items) or "items"
            return (f"The {_TILE_WORD.get(via_station[0].station or '', 'station')} is not a "
                    f"counter. Which counter should we use to pass the {what}?")
        items = list(c.items) or [it for o in others for it in o.items]
        found = True
        break
    if not found and forced:
        c = next((c for c in clauses if c.items), None)
        if c is None:
            return "Which item should we pass, and over which counter?"
        items = list(c.items)
        where = [m for m in _mention_list(c, mentions) if m.counter_like]
        found = True
    if not found:
        return None
    if not items:
        items = _guess_handoff_item(clauses, mentions, ctx)
        if not items:
            return "Which item should we pass: " + " or ".join(
                {"onion": "onions", "tomato": "tomatoes"}[i] for i in _ingredients(ctx)
            ) + " or dishes?"
    what = _plural_items(items)
    counters: list[int] = []
    notes: list[str] = []
    for m in where:
        pid, note, problem = _counter_for(m, ctx)
        if problem:
            return f"{problem}. Which counter should we use to pass the {what}?"
        if note:
            notes.append(note)
        if pid is not None and pid not in counters:
            counters.append(pid)
    near_human = any(m.kind == "nearme" for m in where)
    return Understanding(message=message, query_type=1, intent=Intent.HANDOFF,
                         items=items, giver=giver, taker=taker,
                         counter=counters[0] if counters else None, counters=counters,
                         notes=notes, near_human=near_human, actions=["pass"])


def _guess_handoff_item(clauses: list[_Clause], mentions: list[_Mention],
                        ctx: _Ctx) -> list[ItemName]:
    """ "Put it there and I'll take it to the pot": the item is the recipe's only ingredient."""
    ingredients = _ingredients(ctx)
    to_window = any(m.station == "S" for c in clauses for m in _mention_list(c, mentions)) or \
        any("S" in c.stations for c in clauses)
    if to_window:
        return ["soup"]
    if len(ingredients) == 1:
        return ingredients  # type: ignore[return-value]
    return []


def _read_temporary(message: str, clauses: list[_Clause], mentions: list[_Mention], ctx: _Ctx,
                    forced: bool) -> Understanding | str | None:
    """3: a one-off request to the robot ("bring me a dish", "start the pot now")."""
    for c in clauses:
        doer = _doer(c)
        if doer != "robot" or c.negated:
            continue
        bring = "bring" in c.actions and not c.habit
        one_off = c.urgent or forced or bring or (not c.explicit and not c.habit
                                                  and not c.plural and not c.everything
                                                  and not c.rest)
        if not one_off:
            continue
        found = _temporary_from(message, c, _mention_list(c, mentions), ctx, forced)
        if found is not None:
            return found
    return None


def _temporary_from(message: str, c: _Clause, places: list[_Mention],
                    ctx: _Ctx, forced: bool = False) -> Understanding | str | None:
    acts = set(c.actions)
    stations = [m for m in places if m.station_like and not m.error]
    counters = [m for m in places if m.counter_like]
    errors = [m for m in places if m.error]
    pots = _pots_named(stations, c, ctx)
    entities = {"who": "robot", "actions": list(c.actions), "items": list(c.items)}
    if "cook" in acts:
        if errors:
            return f"{errors[0].error}. Which pot should I start?"
        return Understanding(message=message, query_type=3, intent=Intent.COOK,
                             targets=pots, **entities)
    if acts & {"serve", "plate"} or ("put" in acts and "soup" in c.items and
                                     any(m.station == "S" for m in stations)):
        return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
    wants_delivery = "bring" in acts or bool(acts & {"get", "pass"} and c.to_me)
    if wants_delivery:
        return _delivery_request(message, c, counters, errors, ctx, entities)
    if "put" in acts:
        return _put_request(message, c, pots, counters, errors, ctx, entities)
    if "get" in acts:
        item = _one_item(c, ctx)
        if item is None:
            return "What should I pick up: " + ", ".join(_ingredients(ctx)) + " or a dish?"
        entities["items"] = [item]
        if item == "soup":
            return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
        return Understanding(message=message, query_type=3, intent=Intent.FETCH, **entities)
    item = _one_item(c, ctx)
    if item is not None and not acts & _SPECIFIC_ACTIONS and (c.urgent or forced):
        # "onions, now": the next step of that item for the plan
        entities["items"] = [item]
        if item in ("onion", "tomato"):
            return Understanding(message=message, query_type=3, intent=Intent.FILL_POT,
                                 targets=pots, **entities)
        if item == "dish":
            return Understanding(message=message, query_type=3, intent=Intent.BRING,
                                 near_human=True, **entities)
        return Understanding(message=message, query_type=3, intent=Intent.SERVE, **entities)
    return None


def _delivery_request(message: str, c: _Clause, counters: list[_Mention],
                      errors: list[_Mention], ctx: _Ctx, entities: dict) -> Understanding | str:
    """ "Bring me a dish (on counter 7)": get the item, leave it on a counter for the human."""
    item = _one_item(c, ctx)
    if item is None:
        return "What should I bring you: " + ", ".join(
            f"{'an' if i == 'onion' else 'a'} {i}" for i in _ingredients(ctx)) + " or a dish?"
    if errors:
        return f"{errors[0].error}. Where should I put the {item}?"
    counter, notes = _first_counter(counters, ctx)
    if isinstance(notes, str):
        return notes
    entities["items"] = [item]
    near_human = not counters or any(m.kind == "nearme" for m in counters)
    return Understanding(message=message, query_type=3, intent=Intent.BRING, counter=counter,
                         notes=notes, near_human=near_human, count=c.count or 1, **entities)


def _put_request(message: str, c: _Clause, pots: list[int], counters: list[_Mention],
                 errors: list[_Mention], ctx: _Ctx, entities: dict) -> Understanding | str:
    """ "Put an onion in the pot", "put it down", "put a dish on counter 7"."""
    item = _one_item(c, ctx)
    into_pot = bool(pots) or "P" in c.stations
    down = "drop" in c.tokens  # "put it down", "drop that"
    if errors:
        return f"{errors[0].error}. Where should I put {'the ' + item if item else 'it'}?"
    if into_pot or (item in ("onion", "tomato") and not counters and not down):
        if item is None:
            item = _ingredient_for_pot(c, ctx, into_pot)
            if item is None:
                return ("Which ingredient should I put in the pot: "
                        + " or ".join(_ingredients(ctx)) + "?")
        entities["items"] = [item]
        if item not in ("onion", "tomato"):  # "put the dish in the pot": plate and serve
            return Understanding(message=message, query_type=3, intent=Intent.SERVE,
                                 **entities)
        return Understanding(message=message, query_type=3, intent=Intent.FILL_POT,
                             targets=pots, count=c.count, **entities)
    counter, notes = _first_counter(counters, ctx)
    if isinstance(notes, str):
        return notes
    if item is None or down:
        return Understanding(message=message, query_type=3, intent=Intent.DROP,
                             counter=counter, notes=notes, **entities)
    return _delivery_request(message, c, counters, errors, ctx, entities)


def _ingredient_for_pot(c: _Clause, ctx: _Ctx, into_pot: bool) -> ItemName | None:
    """ "Put it in the pot": what the robot holds, or the recipe's only ingredient."""
    held = ctx.held("robot")
    if held in ("onion", "tomato"):
        return held  # type: ignore[return-value]
    if len(_ingredients(ctx)) == 1 and (into_pot or c.pronoun):
        return _ingredients(ctx)[0]  # type: ignore[return-value]
    return None


def _first_counter(counters: list[_Mention], ctx: _Ctx) -> tuple[int | None, list[str] | str]:
    """The first counter mention resolved: (id or None, notes), or a question (str)."""
    for m in counters:
        pid, note, problem = _counter_for(m, ctx)
        if problem:
            return None, f"{problem}. Which counter should I use?"
        if pid is not None:
            return pid, [note] if note else []
    return None, []


def _pots_named(stations: list[_Mention], c: _Clause, ctx: _Ctx) -> list[int]:
    pots: list[int] = []
    for m in stations:
        if m.pid is not None and m.tile == "P":
            pots.append(m.pid)
        elif m.station and "P" in m.station:
            pots += station_positions(ctx.layout, "P", m.side)
    return list(dict.fromkeys(pots))


def _one_item(c: _Clause, ctx: _Ctx) -> ItemName | None:
    if c.items:
        return c.items[0]
    return None


def _read_preference(message: str, clauses: list[_Clause], mentions: list[_Mention],
                     ctx: _Ctx, forced: bool) -> Understanding | str | None:
    """2: who should do which subtasks ("I'll get the onions", "you do the dishes")."""
    assignments: list[Assignment] = []
    unowned: list[_Clause] = []
    for c in clauses:
        if not c.content:
            continue
        if c.subject == "we" or (c.subject is None and not c.actions):
            unowned.append(c)
            continue
        doer = _doer(c)
        if doer is None:
            continue
        if c.subject is None and not forced and not (c.plural or c.habit or c.everything
                                                     or c.rest or "do" in c.actions):
            continue  # a bare imperative about one thing is a request, not a preference
        if doer == "robot" and not c.habit and not forced and \
                set(c.actions) & _SPECIFIC_ACTIONS == {"bring"} and c.to_me:
            continue  # "bring me onions" is a request
        who = _other(doer) if c.negated else doer
        places = _mention_list(c, mentions)
        stations = list(dict.fromkeys(c.stations))
        if not c.items and not set(c.actions) & _SPECIFIC_ACTIONS:
            stations += [m.station for m in places if m.kind in ("at", "near") and m.station]
            stations += [m.tile for m in places if m.tile and m.tile != "X" and not m.error]
        assignments.append(Assignment(
            who=who, items=c.items,
            actions=[a for a in c.actions if a in _SPECIFIC_ACTIONS],
            stations=list(dict.fromkeys(stations)), everything=c.everything, rest=c.rest,
            skill=c.skill and not c.negated,
            counters=any(m.counter_like for m in places)))
    if not assignments:
        # "let's both do the onions", or a bare "the dishes" said to be a preference
        asked = [c for c in unowned if c.subject == "we" or forced]
        if asked:
            c = asked[0]
            return f"Who should {describe_work(c.items, c.actions, c.stations)}: you or me?"
        return None
    unique: list[Assignment] = []
    for a in assignments:
        same = next((b for b in unique if b.model_dump(exclude={"skill"}) ==
                     a.model_dump(exclude={"skill"})), None)
        if same is None:
            unique.append(a)
        else:
            same.skill = same.skill or a.skill
    assignments = unique
    clash = _contradiction(assignments, ctx)
    if clash:
        return f"You gave {clash} to both of us. Who should do it: you or me?"
    return Understanding(message=message, query_type=2, intent=Intent.PREFERENCE,
                         assignments=assignments, who=assignments[0].who)


# -- contradictions -----------------------------------------------------------

_CATEGORIES: tuple[tuple[TaskType, str | None, str], ...] = (
    (TaskType.GETTING, "onion", "O"), (TaskType.PUTTING, "onion", "P"),
    (TaskType.GETTING, "tomato", "T"), (TaskType.PUTTING, "tomato", "P"),
    (TaskType.OPERATING, None, "P"), (TaskType.GETTING, "dish", "D"),
    (TaskType.GETTING, "soup", "P"), (TaskType.PUTTING, "soup", "S"),
)
"""The kinds of subtask of the standard graph: (type, item, tile of its targets)."""


def matches(a: Assignment, task_type: TaskType, item: str | None, tiles: set[str]) -> bool:
    """Whether a subtask of this type, item and target tiles is what the assignment means.

    Items pick the subtasks of that item (dishes also the plating, which needs a
    dish in hand); actions narrow to getting / putting / cooking / serving /
    plating; stations without items pick the subtasks at that station.
    """
    if a.everything or a.rest:
        return True
    acts = set(a.actions) & _SPECIFIC_ACTIONS
    items = set(a.items)
    if not acts and not items:
        if not a.stations:
            return False
        return any(set(s) & tiles for s in a.stations)
    item_acts = acts & {"get", "put", "bring"}
    other_acts = acts - item_acts
    # "serving soup", "cook the onions": the item only names what the action works on
    redundant = ({"soup"} if other_acts & {"serve", "plate"} else set()) | \
        ({"onion", "tomato"} if "cook" in other_acts else set())
    ok = False
    if "cook" in other_acts:
        ok |= task_type == TaskType.OPERATING
    if "serve" in other_acts:
        ok |= task_type == TaskType.PUTTING and item == "soup" and "S" in tiles
    if "plate" in other_acts:
        ok |= task_type == TaskType.GETTING and item == "soup"
    if item_acts:
        item_ok = not items or item in items
        real = bool(items) or item != "soup"  # "I'll pick things up": not the plating
        if "get" in item_acts:
            ok |= task_type == TaskType.GETTING and item_ok and real
        if "put" in item_acts:
            ok |= task_type == TaskType.PUTTING and item_ok and real
        if "bring" in item_acts:  # carrying a dish to the pot is plating
            ok |= task_type in (TaskType.GETTING, TaskType.PUTTING) and item_ok
            ok |= "dish" in items and task_type == TaskType.GETTING and item == "soup"
    elif items - redundant:
        free = items - redundant
        ok |= item in free or ("dish" in free and task_type == TaskType.GETTING
                               and item == "soup")
    return ok


def _contradiction(assignments: list[Assignment], ctx: _Ctx) -> str | None:
    """A kind of subtask given to both chefs in one message, described, or None."""
    for i, a in enumerate(assignments):
        for b in assignments[i + 1:]:
            if a.who == b.who or a.rest or b.rest:
                continue
            for task_type, item, tile in _CATEGORIES:
                if matches(a, task_type, item, {tile}) and matches(b, task_type, item, {tile}):
                    return ("the " + _plural_items(b.items) if b.items and not b.actions
                            else f"\"{b.describe()}\"")
    return None
