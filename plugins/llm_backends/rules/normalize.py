"""Step 1 of reading a message: one normal spelling for the many ways people type it.

Lowercase, contractions and chat slang expanded, small typos of the words that
matter fixed ("onoin", "conter"), inflections reduced to the table forms, and
multi-word phrases folded into single tokens ("out of my way" -> ``makeway``).
"""

from __future__ import annotations

import re

from hrtml_plugins.llm_backends.rules.lexicon import ACTION_WORDS, ID_KEYWORDS, ITEM_WORDS, word_set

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

_KNOWN_WORDS = word_set("""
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
    # A minus sign stays with its number ("counter -1" names no counter; it is not 1).
    tokens = re.findall(r"(?<![\w)])-\d+|\d+|[a-z]+|[(),#;.!?&]", text)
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
    text = re.sub(rf"\b({ID_KEYWORDS})\s+(?:number\s+)?({words})\b",
                  lambda m: f"{m.group(1)} {_NUMBER_WORDS[m.group(2)]}", text)
    text = re.sub(r"\b(two|three|four|five)\s+(more\s+)?(onions|tomatoes|tomatos|dishes|plates"
                  r"|bowls|soups)\b", lambda m: f"{_NUMBER_WORDS[m.group(1)]} {m.group(3)}", text)
    text = re.sub(rf"\b({words})\s+(steps?|cells?|squares?|tiles?|spaces?)\b",
                  lambda m: f"{_NUMBER_WORDS[m.group(1)]} {m.group(2)}", text)
    return re.sub(rf"\(\s*({words})\s*,\s*({words})\s*\)",
                  lambda m: f"( {_NUMBER_WORDS[m.group(1)]} , {_NUMBER_WORDS[m.group(2)]} )",
                  text)


def apply_corrections(text: str) -> str:
    """Keep what follows the last self-correction ("I'll do onions, actually you do them")."""
    parts = _CORRECTIONS.split(text)
    if len(parts) > 1:
        tail = parts[-1].strip(" ,.;!?")
        if tail:
            return tail
    return text
