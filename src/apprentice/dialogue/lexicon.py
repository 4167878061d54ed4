"""The domain vocabulary of the gluing dialogue: canonical values, their synonyms and aliases.

Every table maps a surface word or phrase (lower case, single spaces) to the canonical slot value
used by the NLU frame and by :class:`apprentice.messages.TaskParameters`. The NLU, the corpus
generator and the NLG all read these tables, so a new synonym added here is understood, generated
for training and spoken back.
"""

from __future__ import annotations

import math

__all__ = [
    "COMMON_WORDS",
    "FIGURINE_ALIASES",
    "FIGURINE_NAMES",
    "FIGURINE_NOUNS",
    "FILLERS",
    "GLUE_TYPES",
    "LENGTH_UNITS",
    "NUMBER_WORDS",
    "ORDINALS",
    "PARAMETER_WORDS",
    "PARTS",
    "PART_NAMES",
    "SIGN_WORDS",
    "SPEED_UNITS",
    "figurine_number_table",
    "figurine_value",
]

#: canonical figurine value -> its spoken name (what the NLG says)
FIGURINE_NAMES: dict[str, str] = {
    "figurine_one": "the bear",
    "figurine_two": "the rabbit",
    "figurine_three": "the duck",
}

#: phrase -> canonical figurine ("the bear" = figurine one)
FIGURINE_ALIASES: dict[str, str] = {
    "bear": "figurine_one",
    "teddy": "figurine_one",
    "teddy bear": "figurine_one",
    "rabbit": "figurine_two",
    "bunny": "figurine_two",
    "hare": "figurine_two",
    "duck": "figurine_three",
    "duckling": "figurine_three",
}

#: nouns that, followed by a number, name a figurine ("figurine 2", "workpiece two")
FIGURINE_NOUNS: tuple[str, ...] = ("figurine", "figure", "workpiece", "piece", "statuette")

_NUMBER_TO_FIGURINE = {1: "figurine_one", 2: "figurine_two", 3: "figurine_three"}


def figurine_number_table() -> dict[int, str]:
    """A copy of the table of figurine numbers (1 -> ``"figurine_one"`` ...)."""
    return dict(_NUMBER_TO_FIGURINE)


def figurine_value(number: float) -> str | None:
    """The canonical figurine for its number, or None if there is no such figurine."""
    if not math.isfinite(number) or number != int(number):
        return None
    return _NUMBER_TO_FIGURINE.get(int(number))


#: phrase -> canonical part (segment of the figurine)
PARTS: dict[str, str] = {
    "outline": "outline",
    "contour": "outline",
    "edge": "outline",
    "edges": "outline",
    "border": "outline",
    "perimeter": "outline",
    "silhouette": "outline",
    "whole figurine": "outline",
    "whole thing": "outline",
    "head": "head",
    "face": "head",
    "body": "body",
    "torso": "body",
    "belly": "body",
    "trunk": "body",
}

#: canonical part -> how the NLG names it
PART_NAMES: dict[str, str] = {"outline": "the outline", "head": "the head", "body": "the body"}

#: phrase -> canonical glue type
GLUE_TYPES: dict[str, str] = {
    "continuous": "continuous",
    "continuously": "continuous",
    "continual": "continuous",
    "line": "continuous",
    "bead": "continuous",
    "solid": "continuous",
    "uninterrupted": "continuous",
    "stripe": "continuous",
    "point": "point",
    "points": "point",
    "pointwise": "point",
    "dot": "point",
    "dots": "point",
    "dotted": "point",
    "spot": "point",
    "spots": "point",
    "drops": "point",
    "droplets": "point",
    "dabs": "point",
}

#: unit word -> factor to millimetres per second (the word precedes "/s")
SPEED_UNITS: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}

#: words that make the number after them negative ("minus 20")
SIGN_WORDS: frozenset[str] = frozenset({"minus", "negative"})

#: length unit -> factor to millimetres
LENGTH_UNITS: dict[str, float] = {"mm": 1.0, "cm": 10.0}

#: phrase -> parameter a question or a change is about
PARAMETER_WORDS: dict[str, str] = {
    "speed": "speed_mm_s",
    "velocity": "speed_mm_s",
    "pace": "speed_mm_s",
    "feed rate": "speed_mm_s",
    "glue type": "glue_type",
    "type of glue": "glue_type",
    "kind of glue": "glue_type",
    "gluing mode": "glue_type",
    "glue mode": "glue_type",
    "spacing": "point_spacing_mm",
    "point spacing": "point_spacing_mm",
    "distance between points": "point_spacing_mm",
    "distance between the points": "point_spacing_mm",
    "distance between dots": "point_spacing_mm",
    "part": "part",
    "segment": "part",
}

#: number words -> value (compounds such as "thirty five" are summed by the pre-processor)
NUMBER_WORDS: dict[str, int] = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13,
    "fourteen": 14, "fifteen": 15, "sixteen": 16, "seventeen": 17, "eighteen": 18,
    "nineteen": 19, "twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60,
    "seventy": 70, "eighty": 80, "ninety": 90,
}  # fmt: skip

#: ordinal words -> value; used only before a figurine or task noun ("the second figurine")
ORDINALS: dict[str, int] = {"first": 1, "second": 2, "third": 3}

#: words that carry no meaning for the NLU and are dropped before matching
FILLERS: frozenset[str] = frozenset(
    {"please", "uh", "uhh", "um", "umm", "uhm", "er", "erm", "hmm", "ah", "eh", "kindly",
     "just", "maybe", "perhaps", "quickly", "now", "then", "robot", "apprentice", "kuka",
     "mate", "buddy", "pls", "plz", "really", "basically", "sir", "yo", "oops", "whoops"}
)  # fmt: skip

#: common English words outside the grammar; spelling correction leaves them alone, so that
#: "here" is not "corrected" into "hare" nor "bad" into "bead"
COMMON_WORDS: frozenset[str] = frozenset(
    """
a about above after again against ago all almost alone along already also although always am
among an and another any anybody anyone anything anyway are area around as ask asked at away
back bad be because become been before began behind being below best better between big both
bring brought but buy by call came can car care carry case cause change check child clear close
cold come could course cut dark day dear did different do does dog done door down draw drive
during each early easy eat either else end enough even ever every everyone example eye fact
fall family far feel feet felt few find first fish food foot for form found friend from front
full game gave get girl give given glad goes going gone got great green ground group grow had
half hand happen happy hard has hat have he hear heard help her here hers high him his hit hold
home hope hot hour house how however idea if important in inside into is it its itself joke
keep kept kid kind knew know land large last late later lay lead learn least leave left less
let life light like line little live long look lose lost lot love low made main make man many
may me mean men might mind mine miss money month more morning most mother move much must my
myself name near need never new news next nice night no none nor not note nothing notice now
number of off often oh old on once one only open or order other our out outside over own page
paper part people perhaps person pick place plan play point poor possible power present pretty
probably problem pull push put question quite rain ran rather reach read ready real reason red
remember rest right road room round run said same saw say school sea second see seem seen self
sense sent set several shall she short should show side simple since sing sit size sleep slow
small so some someone something sometimes soon sorry sound speak stand start state stay step
still stood story strong such sun suppose sure table take talk tell than thank that the their
them then there these they thing think this those though thought through time to today together
told too took top toward tried true try turn under until up upon us use usual very voice wait
walk wall want warm was watch water way we weather week well went were what whatever when where
whether which while white who whole whom whose why wide will wind with within without woman
wonder word work world would write wrong year yes yet you young your yours
""".split()
)
