"""Authored hand-shape gestures: the fingers carry the meaning (counting, thumbs, OK, pointing).

Each gesture is a right-hand (or two-hand) key pose given by world targets: where the
wrist goes, where the fingers point and where the palm faces. It is performed as raise,
hold (with a small beat, as people stress the word), lower, with eased moves. Variants
change the height and the tempo; left-hand versions come from mirroring.
"""

from __future__ import annotations

from dataclasses import dataclass

from gesticulate.library.draft import Draft
from gesticulate.library.handshapes import SHAPES
from gesticulate.library.pose import ArmTarget, KeyPose, Poser, schedule
from gesticulate.skeleton import Skeleton

Vec = tuple[float, float, float]


@dataclass(frozen=True)
class AuthoredSpec:
    """A right-hand key pose; ``both`` mirrors it onto the left hand too."""

    type: str
    shape: str
    wrist: Vec
    fingers: Vec
    palm: Vec
    both: bool = False
    pole: Vec | None = None
    beat: Vec = (0.0, 2.0, 0.0)  # wrist offset at the stressed moment of the hold, cm
    head: Vec = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Variant:
    name: str
    lift: float  # cm added to the wrist height
    reach: float  # cm added forward
    tempo: float  # > 1 is quicker


VARIANTS = (
    Variant("chest height, moderate tempo", 0.0, 0.0, 1.0),
    Variant("higher, quicker", 9.0, 3.0, 1.35),
    Variant("lower, slower", -8.0, 2.0, 0.75),
)

_UP: Vec = (0.0, 1.0, 0.12)
_FACING: Vec = (0.0, 0.05, 1.0)

SPECS: tuple[AuthoredSpec, ...] = (
    AuthoredSpec("FINGERS_ONE", "one", (-21.0, 138.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("FINGERS_TWO", "two", (-21.0, 138.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("FINGERS_THREE", "three", (-21.0, 138.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("FINGERS_FOUR", "four", (-21.0, 138.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("FINGERS_FIVE", "five", (-21.0, 138.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("VICTORY", "victory", (-23.0, 142.0, 26.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("OK_SIGN", "ok", (-21.0, 136.0, 28.0), fingers=_UP, palm=_FACING),
    AuthoredSpec("THUMBS_UP", "thumb_up", (-18.0, 120.0, 34.0), fingers=(0.1, 0.0, 1.0), palm=(1.0, 0.0, 0.0)),
    AuthoredSpec("THUMBS_DOWN", "thumb_up", (-18.0, 118.0, 34.0), fingers=(0.1, 0.0, 1.0), palm=(-1.0, 0.0, 0.0),
                 beat=(0.0, -2.5, 0.0)),
    AuthoredSpec("POINT_SELF", "point", (-5.0, 124.0, 27.0), fingers=(0.55, 0.05, -0.85), palm=(0.0, -1.0, -0.2),
                 pole=(-1.0, -0.6, 0.0), beat=(0.0, 0.0, -2.0)),
    AuthoredSpec("POINT_LISTENER", "point", (-14.0, 128.0, 46.0), fingers=(0.1, -0.05, 1.0), palm=(0.4, -1.0, 0.0),
                 beat=(0.0, -1.0, 3.0)),
    AuthoredSpec("POINT_UP", "point", (-22.0, 163.0, 14.0), fingers=(0.0, 1.0, 0.05), palm=(0.0, 0.0, 1.0)),
    AuthoredSpec("FIST", "fist", (-20.0, 140.0, 26.0), fingers=(0.0, 1.0, 0.1), palm=(0.0, 0.0, -1.0), beat=(0.0, 4.0, 0.0)),
    AuthoredSpec("A_LITTLE_BIT", "pinch", (-18.0, 140.0, 30.0), fingers=(0.15, 1.0, 0.1), palm=(0.2, 0.0, -1.0),
                 beat=(0.0, 1.0, 0.0)),
    AuthoredSpec("STOP", "open_palm", (-16.0, 138.0, 44.0), fingers=(0.0, 1.0, 0.1), palm=(0.0, 0.0, 1.0),
                 beat=(0.0, 0.0, 3.0)),
    AuthoredSpec("OPEN_PALMS", "open_palm", (-25.0, 108.0, 32.0), fingers=(-0.35, 0.15, 1.0), palm=(-0.1, 1.0, 0.0),
                 both=True, beat=(-2.0, 1.5, 0.0), head=(0.0, 0.0, 0.08)),
    AuthoredSpec("CALM_DOWN", "open_palm", (-22.0, 112.0, 34.0), fingers=(0.1, 0.0, 1.0), palm=(0.0, -1.0, 0.0),
                 both=True, beat=(0.0, -6.0, 0.0)),
)


def _mirror_vec(v: Vec) -> Vec:
    return (-v[0], v[1], v[2])


def _targets(spec: AuthoredSpec, variant: Variant, beat: float) -> KeyPose:
    wrist = (spec.wrist[0] + spec.beat[0] * beat, spec.wrist[1] + variant.lift + spec.beat[1] * beat,
             spec.wrist[2] + variant.reach + spec.beat[2] * beat)
    right = ArmTarget(wrist=wrist, finger_dir=spec.fingers, palm=spec.palm, shape=SHAPES[spec.shape], pole=spec.pole)
    arms = {"Right": right}
    if spec.both:
        pole = None if spec.pole is None else _mirror_vec(spec.pole)
        arms["Left"] = ArmTarget(wrist=_mirror_vec(wrist), finger_dir=_mirror_vec(spec.fingers),
                                 palm=_mirror_vec(spec.palm), shape=SHAPES[spec.shape], pole=pole)
    return KeyPose(arms=arms, head=spec.head)


def perform(spec: AuthoredSpec, variant: Variant) -> list[tuple[float, float, KeyPose]]:
    """Raise, a beat in the hold, settle, (lower: added by :func:`schedule`)."""
    k = 1.0 / variant.tempo
    raise_s, half_hold = 0.55 * k, 0.5 * k
    held = _targets(spec, variant, 0.0)
    stressed = _targets(spec, variant, 1.0)
    return [(0.0, raise_s, held), (raise_s, half_hold, stressed), (raise_s + half_hold, half_hold, held)]


def authored_drafts(skeleton: Skeleton) -> list[Draft]:
    poser = Poser(skeleton)
    out: list[Draft] = []
    for spec in SPECS:
        variants = VARIANTS if spec.both else VARIANTS[:2]
        for variant in variants:
            motion = schedule(poser, perform(spec, variant), meta={"name": spec.type})
            side = "both" if spec.both else "right"
            hand = "both hands" if spec.both else "right hand"
            out.append(Draft(spec.type, motion, "authored", f"authored:{spec.type.lower()}", f"{hand}, {variant.name}", side,
                             asymmetric=not spec.both))
    return out
