"""Meaningful hand shapes (counting, thumbs, OK, pointing, pinch), as finger flexion.

Angles are degrees per finger joint (base, middle, tip) in the sense of
:class:`gesticulate.motion.hands.HandShape`: flexion towards the palm, spread away from
the middle finger, thumb opposition under the palm.
"""

from __future__ import annotations

from gesticulate.motion.hands import RELAXED, HandShape

_CURLED = (88.0, 100.0, 55.0)
_STRAIGHT = (0.0, 2.0, 2.0)
# A thumb folded across the curled fingers (fist, counting where the thumb is not shown).
_THUMB_TUCKED = (38.0, 30.0, 25.0)
_TUCK_OPPOSITION = 62.0


def _shape(extended: set[str], thumb: str = "tucked", spread: dict[str, float] | None = None) -> HandShape:
    flex = {f: (_STRAIGHT if f in extended else _CURLED) for f in ("Index", "Middle", "Ring", "Pinky")}
    if thumb == "tucked":
        flex["Thumb"] = _THUMB_TUCKED
        opposition = _TUCK_OPPOSITION
    else:
        flex["Thumb"] = (0.0, 0.0, 0.0)
        opposition = 0.0
    return HandShape(flex=flex, spread=spread or {}, thumb_opposition=opposition)


FIST = _shape(set())
POINT = _shape({"Index"})
ONE = POINT
TWO = _shape({"Index", "Middle"}, spread={"Index": 6.0, "Middle": -4.0})
VICTORY = _shape({"Index", "Middle"}, spread={"Index": 12.0, "Middle": -10.0})
THREE = _shape({"Index", "Middle", "Ring"}, spread={"Index": 7.0, "Ring": 6.0})
FOUR = _shape({"Index", "Middle", "Ring", "Pinky"}, spread={"Index": 7.0, "Ring": 6.0, "Pinky": 12.0})
FIVE = _shape({"Index", "Middle", "Ring", "Pinky"}, thumb="out",
              spread={"Thumb": 30.0, "Index": 8.0, "Ring": 7.0, "Pinky": 14.0})
# The thumb turned out square to the fingers (its rest bone is diagonal), so it points
# straight up when the fist faces sideways.
THUMB_UP = HandShape(flex={**FIST.flex, "Thumb": (-5.0, 0.0, 0.0)}, spread={"Thumb": 40.0})
OPEN_PALM = HandShape(
    flex={"Thumb": (0.0, 5.0, 5.0), "Index": (4.0, 6.0, 4.0), "Middle": (4.0, 6.0, 4.0),
          "Ring": (5.0, 7.0, 4.0), "Pinky": (6.0, 8.0, 5.0)},
    spread={"Thumb": 18.0, "Index": 4.0, "Ring": 3.0, "Pinky": 7.0},
)
# Thumb and index tips meet in a ring; the other three fingers stand out, fanned.
OK_SIGN = HandShape(
    flex={"Thumb": (6.0, 10.0, 8.0), "Index": (48.0, 62.0, 38.0), "Middle": (6.0, 8.0, 4.0),
          "Ring": (8.0, 10.0, 5.0), "Pinky": (10.0, 12.0, 6.0)},
    spread={"Ring": 6.0, "Pinky": 14.0},
    thumb_opposition=60.0,
)
# "A little bit": thumb and index nearly meet, a small gap between the tips.
PINCH = HandShape(
    flex={"Thumb": (18.0, 18.0, 14.0), "Index": (48.0, 62.0, 38.0), "Middle": _CURLED,
          "Ring": _CURLED, "Pinky": _CURLED},
    thumb_opposition=40.0,
)

# "Exactly": thumb and index tips touch (precision grip), the other fingers loosely curled.
PRECISION = HandShape(
    flex={"Thumb": (14.0, 16.0, 12.0), "Index": (52.0, 66.0, 40.0), "Middle": (60.0, 70.0, 40.0),
          "Ring": (70.0, 80.0, 45.0), "Pinky": (75.0, 85.0, 45.0)},
    thumb_opposition=55.0,
)
# Telephone: thumb and little finger out, the middle three curled.
PHONE = HandShape(flex={**FIST.flex, "Thumb": (-5.0, 0.0, 0.0), "Pinky": _STRAIGHT},
                  spread={"Thumb": 40.0, "Pinky": 18.0})
# Zero: every finger curved round to meet the thumb, an O.
ZERO = HandShape(
    flex={"Thumb": (12.0, 18.0, 14.0), "Index": (42.0, 55.0, 35.0), "Middle": (45.0, 58.0, 36.0),
          "Ring": (48.0, 60.0, 36.0), "Pinky": (52.0, 62.0, 36.0)},
    thumb_opposition=58.0,
)
# Air quotes: index and middle up and then hooked.
QUOTE_HOOK = HandShape(flex={**TWO.flex, "Index": (20.0, 75.0, 45.0), "Middle": (20.0, 75.0, 45.0)}, spread=TWO.spread,
                       thumb_opposition=_TUCK_OPPOSITION)
# A cupped open hand (round things, behind the ear).
CUP = HandShape(
    flex={"Thumb": (8.0, 14.0, 10.0), "Index": (22.0, 26.0, 16.0), "Middle": (22.0, 26.0, 16.0),
          "Ring": (24.0, 28.0, 16.0), "Pinky": (26.0, 30.0, 18.0)},
    spread={"Thumb": 16.0, "Index": 2.0, "Pinky": 3.0},
    thumb_opposition=30.0,
)
# Holding something round (a steering wheel): a loose fist.
GRIP = HandShape(flex={f: (60.0, 70.0, 40.0) for f in ("Index", "Middle", "Ring", "Pinky")} | {"Thumb": (20.0, 25.0, 20.0)},
                 thumb_opposition=50.0)
# Money: the thumb rubs across the first two fingertips, between these two shapes.
RUB_NEAR = HandShape(flex={"Thumb": (10.0, 10.0, 8.0), "Index": (40.0, 45.0, 25.0), "Middle": (42.0, 48.0, 25.0),
                           "Ring": _CURLED, "Pinky": _CURLED}, thumb_opposition=45.0)
RUB_FAR = HandShape(flex={"Thumb": (22.0, 20.0, 15.0), "Index": (48.0, 52.0, 30.0), "Middle": (50.0, 55.0, 30.0),
                          "Ring": _CURLED, "Pinky": _CURLED}, thumb_opposition=60.0)
# Walking fingers: index and middle pointing down, bending in turn.
WALK_A = HandShape(flex={**FIST.flex, "Index": (5.0, 5.0, 3.0), "Middle": (35.0, 30.0, 10.0)}, thumb_opposition=_TUCK_OPPOSITION)
WALK_B = HandShape(flex={**FIST.flex, "Index": (35.0, 30.0, 10.0), "Middle": (5.0, 5.0, 3.0)}, thumb_opposition=_TUCK_OPPOSITION)
# Typing: fingers curved over the keys.
TYPING = HandShape(flex={"Thumb": (10.0, 10.0, 8.0), "Index": (30.0, 40.0, 20.0), "Middle": (35.0, 42.0, 20.0),
                         "Ring": (35.0, 42.0, 20.0), "Pinky": (38.0, 45.0, 22.0)}, thumb_opposition=20.0)

SHAPES: dict[str, HandShape] = {
    "relaxed": RELAXED, "fist": FIST, "point": POINT, "one": ONE, "two": TWO, "three": THREE, "four": FOUR,
    "five": FIVE, "victory": VICTORY, "thumb_up": THUMB_UP, "open_palm": OPEN_PALM, "ok": OK_SIGN, "pinch": PINCH,
    "precision": PRECISION, "phone": PHONE, "zero": ZERO, "quote_hook": QUOTE_HOOK, "cup": CUP, "grip": GRIP,
    "rub_near": RUB_NEAR, "rub_far": RUB_FAR, "walk_a": WALK_A, "walk_b": WALK_B, "typing": TYPING,
}

# Which fingers a shape shows straight, for tests and for the contact sheet's check.
EXTENDED: dict[str, frozenset[str]] = {
    "fist": frozenset(), "point": frozenset({"Index"}), "one": frozenset({"Index"}),
    "two": frozenset({"Index", "Middle"}), "victory": frozenset({"Index", "Middle"}),
    "three": frozenset({"Index", "Middle", "Ring"}), "four": frozenset({"Index", "Middle", "Ring", "Pinky"}),
    "five": frozenset({"Thumb", "Index", "Middle", "Ring", "Pinky"}), "thumb_up": frozenset({"Thumb"}),
    "phone": frozenset({"Thumb", "Pinky"}),
}
