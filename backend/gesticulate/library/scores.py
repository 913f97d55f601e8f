"""Authored gestures with several key poses: sweeps, time lines, circles, shrugs, contact with the body.

Each gesture is a short score of steps; a step is a key pose (the right hand's wrist point,
finger and palm directions and hand shape, the left hand's too or mirrored from the right,
a head turn and a shrug) reached over ``move`` seconds and held for ``hold``. The poser's
two-bone solve places the arms; :func:`~gesticulate.library.pose.schedule` stretches moves
that would be faster than a person's, and adds the rise from rest and the return.

Variants scale the gesture's space about its first key (larger and higher and quicker, or
smaller and lower and slower). Gestures that touch the body (temple, lips, chest, ear) only
change tempo, so the contact stays. One-hand gestures are also stored mirrored by the build;
which hand plays is chosen at placement.

Coordinates: centimetres on the canonical skeleton at rest, +X the character's left, +Y up,
+Z forward; shoulders at (+-17, 137, -2), arm reach 53 cm. Right-hand points have X < 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from gesticulate.library.draft import Draft
from gesticulate.library.handshapes import SHAPES
from gesticulate.library.pose import ArmTarget, KeyPose, Poser, schedule
from gesticulate.skeleton import Skeleton

Vec = tuple[float, float, float]

FWD: Vec = (0.0, 0.0, 1.0)
UPW: Vec = (0.0, 1.0, 0.0)
DOWNW: Vec = (0.0, -1.0, 0.0)
MIDLINE: Vec = (1.0, 0.0, 0.0)  # for the right hand: towards the body's middle
FACING: Vec = (0.0, 0.05, 1.0)  # palm to the listener


@dataclass(frozen=True)
class Hand:
    wrist: Vec
    fingers: Vec
    palm: Vec
    shape: str = "open_palm"
    pole: Vec | None = None

    def moved(self, d: Vec) -> Hand:
        return replace(self, wrist=_add(self.wrist, d))

    def shaped(self, shape: str) -> Hand:
        return replace(self, shape=shape)


@dataclass(frozen=True)
class Step:
    move: float  # seconds to reach this key from the previous one
    right: Hand | None  # None: the arm at its natural rest
    left: Hand | None = None  # ignored for symmetric scores (mirrored from the right)
    head: Vec = (0.0, 0.0, 0.0)
    shrug: float = 0.0
    hold: float = 0.0


@dataclass(frozen=True)
class Score:
    type: str
    name: str
    steps: tuple[Step, ...]
    sym: bool = False  # the left hand mirrors the right at every step
    contact: bool = False  # touches the body: variants change the tempo only
    variants: int = 2


@dataclass(frozen=True)
class Variant:
    name: str
    size: float
    lift: float
    tempo: float


VARIANTS = (
    Variant("as scored", 1.0, 0.0, 1.0),
    Variant("larger, higher, quicker", 1.25, 5.0, 1.3),
    Variant("smaller, lower, slower", 0.75, -5.0, 0.8),
)


def _add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def mirror_vec(v: Vec) -> Vec:
    return (-v[0], v[1], v[2])


def mirror_hand(h: Hand) -> Hand:
    pole = None if h.pole is None else mirror_vec(h.pole)
    return Hand(mirror_vec(h.wrist), mirror_vec(h.fingers), mirror_vec(h.palm), h.shape, pole)


def _target(h: Hand) -> ArmTarget:
    return ArmTarget(wrist=h.wrist, finger_dir=h.fingers, palm=h.palm, shape=SHAPES[h.shape], pole=h.pole)


def _scaled(h: Hand | None, home: Vec, v: Variant) -> Hand | None:
    if h is None:
        return None
    w = tuple(home[i] + v.size * (h.wrist[i] - home[i]) for i in range(3))
    return replace(h, wrist=(w[0], w[1] + v.lift, w[2]))


def perform(score: Score, variant: Variant) -> list[tuple[float, float, KeyPose]]:
    """The score's steps as ``(start, duration, pose)`` for :func:`schedule`."""
    v = replace(variant, size=1.0, lift=0.0) if score.contact else variant
    first = score.steps[0]
    home = (first.right or first.left or Hand((0.0, 0.0, 0.0), FWD, UPW)).wrist
    k = 1.0 / v.tempo
    out, t = [], 0.0
    for s in score.steps:
        right = _scaled(s.right, home, v)
        left = mirror_hand(right) if score.sym and right is not None else _scaled(s.left, mirror_vec(home), v)
        arms = {side: _target(h) for side, h in (("Right", right), ("Left", left)) if h is not None}
        out.append((t, s.move * k, KeyPose(arms=arms, head=s.head, shrug=s.shrug)))
        t += (s.move + s.hold) * k
    # The last key is held too: the same pose again once its hold is over (schedule then returns to rest).
    return [*out, (t, 0.0, out[-1][2])]


def beat(hand: Hand, offset: Vec, n: int = 1, head: Vec = (0.0, 0.0, 0.0), shrug: float = 0.0,
         hold: float = 0.25, left: Hand | None = None) -> tuple[Step, ...]:
    """Raise to a key pose, ``n`` stresses towards ``offset`` and back, hold."""
    steps = [Step(0.55, hand, left, head, shrug)]
    for _ in range(n):
        steps += [Step(0.22, hand.moved(offset), None if left is None else left.moved(mirror_vec(offset)), head, shrug),
                  Step(0.22, hand, left, head, shrug)]
    return (*steps[:-1], replace(steps[-1], hold=hold))


def path(points: list[Hand], move: float, head: Vec = (0.0, 0.0, 0.0), first: float = 0.5,
         hold: float = 0.25) -> tuple[Step, ...]:
    """Through the points in turn (the first reached from rest in ``first`` seconds)."""
    steps = [Step(first if i == 0 else move, p, None, head) for i, p in enumerate(points)]
    return (*steps[:-1], replace(steps[-1], hold=hold))


def circle(centre: Vec, radius: float, plane: str, n: int, hand: Hand) -> list[Hand]:
    """``n`` points round a circle in the ``xy``, ``xz`` or ``yz`` plane, starting at the top/front."""
    a, b = {"xy": (1, 0), "xz": (2, 0), "yz": (1, 2)}[plane]
    out = []
    for i in range(n):
        ang = 2 * math.pi * i / 8
        w = list(centre)
        w[a] += radius * math.cos(ang)
        w[b] -= radius * math.sin(ang)
        out.append(replace(hand, wrist=(w[0], w[1], w[2])))
    return out


def _h(x: float, y: float, z: float, fingers: Vec, palm: Vec, shape: str = "open_palm", pole: Vec | None = None) -> Hand:
    return Hand((x, y, z), fingers, palm, shape, pole)


_OUT_ELBOW: Vec = (-1.0, -0.4, 0.0)  # hand near the head: elbow out to the side


def _wheel(a_deg: float) -> tuple[Hand, Hand]:
    a = math.radians(a_deg)
    r = _h(-18 * math.cos(a), 118 - 18 * math.sin(a), 34, (0.4, 0.3, 1.0), MIDLINE, "grip")
    lft = _h(18 * math.cos(a), 118 + 18 * math.sin(a), 34, (-0.4, 0.3, 1.0), (-1.0, 0.0, 0.0), "grip")
    return r, lft


def _two_hands(right: list[Hand], left: list[Hand], move: float, head: Vec = (0.0, 0.0, 0.0), shrug: float = 0.0,
               first: float = 0.5, hold: float = 0.3) -> tuple[Step, ...]:
    steps = [Step(first if i == 0 else move, r, lf, head, shrug) for i, (r, lf) in enumerate(zip(right, left, strict=True))]
    return (*steps[:-1], replace(steps[-1], hold=hold))


def _scores() -> tuple[Score, ...]:
    s: list[Score] = []
    add = s.append
    # --- numbers and sizes --------------------------------------------------------------------
    add(Score("FINGERS_TEN", "both_hands_ten", beat(_h(-24, 138, 28, (0, 1, 0.12), FACING, "five"), (0, 2, 0)),
              sym=True, variants=3))
    for gap in (6.0, 12.0, 20.0):
        add(Score("SMALL", f"hands_{gap:.0f}cm_apart",
                  beat(_h(-(gap / 2 + 2), 118, 32, (0, 0.2, 1), MIDLINE), (0.5, 0, 0), n=2), sym=True))
    for span, z in ((60.0, 32.0), (80.0, 28.0), (96.0, 20.0)):
        add(Score("BIG", f"arms_{span:.0f}cm_apart",
                  beat(_h(-span / 2, 124, z, (-0.2, 0.1, 1), MIDLINE), (-3, 1, 0), head=(-0.05, 0, 0)), sym=True))
    add(Score("TALL", "flat_hand_high", beat(_h(-30, 162, 24, FWD, DOWNW), (0, -2, 0), head=(-0.12, 0, 0))))
    add(Score("SHORT", "flat_hand_low", beat(_h(-30, 97, 26, FWD, DOWNW), (0, 2, 0), head=(0.2, 0, 0))))
    add(Score("LONG", "hands_draw_apart",
              (Step(0.45, _h(-4, 122, 32, (0, 0.2, 1), MIDLINE, "precision")),
               Step(0.8, _h(-46, 122, 24, (-0.2, 0.2, 1), MIDLINE, "precision"), hold=0.3)), sym=True, variants=3))
    add(Score("HEAVY", "palms_up_sinking",
              (Step(0.5, _h(-22, 114, 30, FWD, UPW, "cup")),
               Step(0.65, _h(-22, 100, 30, FWD, UPW, "cup"), head=(0.1, 0, 0), shrug=0.12, hold=0.3)), sym=True))
    add(Score("A_LITTLE_BIT", "pinch_beats", beat(_h(-18, 138, 30, (0.15, 1, 0.1), (0.2, 0, -1), "pinch"), (0, -2, 2), n=2)))
    # --- pointing, people, places -------------------------------------------------------------
    add(Score("THEY", "open_hand_aside", beat(_h(-38, 118, 32, (-0.75, 0.1, 0.65), (0.1, 1, 0.1)), (-3, 0, 2),
                                              head=(0, -0.25, 0))))
    add(Score("THEY", "index_aside", beat(_h(-36, 125, 34, (-0.7, 0, 0.7), DOWNW, "point"), (-2, 0, 2), n=2,
                                          head=(0, -0.2, 0))))
    add(Score("DOWN_THERE", "index_down", beat(_h(-22, 108, 34, (0, -0.7, 0.7), MIDLINE, "point"), (0, -2, 2),
                                               head=(0.25, 0, 0))))
    add(Score("FAR", "arm_outstretched", beat(_h(-34, 146, 44, (-0.3, 0.2, 1), DOWNW, "point"), (-1, 1, 3),
                                              head=(-0.05, -0.15, 0), hold=0.5)))
    add(Score("SIDE", "open_hand_to_side", beat(_h(-48, 122, 18, (-1, 0.1, 0.3), (0, 1, 0.2)), (-3, 0, 0),
                                                head=(0, -0.3, 0))))
    add(Score("SIDE", "index_to_side", beat(_h(-45, 128, 20, (-1, 0, 0.2), DOWNW, "point"), (-2, 0, 0), n=2,
                                            head=(0, -0.3, 0))))
    add(Score("WE", "listener_then_chest",
              (Step(0.45, _h(-16, 120, 42, (0.05, 0, 1), (0.3, 1, 0))),
               Step(0.5, _h(-10, 124, 17, (1, 0.3, 0), (0, 0, -1)), hold=0.35))))
    add(Score("WE", "both_hands_gather_in",
              (Step(0.45, _h(-30, 118, 34, (0.3, 0.1, 1), (0.6, 0.6, 0))),
               Step(0.5, _h(-12, 124, 17, (0.8, 0.4, 0), (0, 0, -1)), hold=0.3)), sym=True))
    add(Score("ALL", "palm_down_sweep", path([_h(-4, 114, 36, (0.4, 0, 1), DOWNW), _h(-46, 114, 22, (-0.6, 0, 0.8), DOWNW)],
                                             0.6, first=0.45)))
    add(Score("ALL", "both_palms_sweep_out", path([_h(-6, 116, 36, (0.3, 0, 1), DOWNW), _h(-46, 114, 22, (-0.6, 0, 0.8), DOWNW)],
                                                  0.6, first=0.45), sym=True))
    # --- relations ----------------------------------------------------------------------------
    add(Score("TOGETHER", "hands_meet", path([_h(-32, 118, 28, (0.1, 0.3, 1), MIDLINE), _h(-4, 118, 32, (0.1, 0.3, 1), MIDLINE)],
                                             0.45, first=0.45, hold=0.4), sym=True, variants=3))
    add(Score("APART", "hands_part", path([_h(-4, 118, 32, (0.1, 0.3, 1), MIDLINE), _h(-36, 118, 28, (-0.1, 0.3, 1), MIDLINE)],
                                          0.45, first=0.45, hold=0.35), sym=True, variants=3))
    add(Score("BETWEEN", "parallel_hands_chop", beat(_h(-10, 118, 30, FWD, MIDLINE), (0, -5, 0), n=2), sym=True, variants=3))
    add(Score("SAME", "index_fingers_side_by_side", beat(_h(-4.5, 116, 30, (0.05, 0, 1), DOWNW, "point"), (0, 0, 5)),
              sym=True, variants=3))
    up_r, lo_r = _h(-12, 130, 30, (0.2, 0.2, 1), MIDLINE), _h(-12, 114, 32, (0.2, 0.2, 1), MIDLINE)
    up_l, lo_l = mirror_hand(up_r), mirror_hand(lo_r)
    add(Score("CHANGE", "hands_swap_places", _two_hands([up_r, lo_r, up_r], [lo_l, up_l, lo_l], 0.4)))
    add(Score("FOCUS", "hands_narrow_forward",
              (Step(0.5, _h(-16, 122, 22, FWD, MIDLINE)), Step(0.45, _h(-9, 122, 42, (0.1, 0, 1), MIDLINE), hold=0.35)),
              sym=True, variants=3))
    # --- quantity and time --------------------------------------------------------------------
    add(Score("UP", "palm_up_rises", path([_h(-22, 104, 30, (0, 0.1, 1), UPW), _h(-22, 136, 30, (0, 0.1, 1), UPW)], 0.6)))
    add(Score("UP", "both_palms_rise", path([_h(-22, 104, 30, (0, 0.1, 1), UPW), _h(-24, 134, 30, (0, 0.1, 1), UPW)], 0.6),
              sym=True))
    add(Score("DOWN", "palm_down_sinks", path([_h(-22, 134, 30, FWD, DOWNW), _h(-22, 102, 30, FWD, DOWNW)], 0.6)))
    add(Score("DOWN", "both_palms_sink", path([_h(-22, 132, 30, FWD, DOWNW), _h(-24, 104, 30, FWD, DOWNW)], 0.6), sym=True))
    add(Score("BEFORE", "over_the_shoulder",
              path([_h(-22, 124, 28, (0, 0.2, 1), MIDLINE), _h(-30, 142, 6, (0, 0.5, -1), MIDLINE)], 0.5, first=0.45, hold=0.3)))
    add(Score("BEFORE", "back_along_time_line",
              path([_h(-12, 120, 32, (0, 0.2, 1), UPW), _h(-45, 120, 26, (-0.5, 0.2, 0.8), UPW)], 0.55, first=0.45)))
    add(Score("LATER", "forward_along_time_line",
              path([_h(-20, 118, 24, (0, 0.2, 1), MIDLINE), _h(-22, 124, 46, (0, 0.3, 1), MIDLINE)], 0.5, first=0.45, hold=0.3)))
    add(Score("LATER", "roll_forward", path([_h(-20, 122, 26, (0, 0.5, 1), MIDLINE), _h(-22, 128, 38, (0, 0.2, 1), MIDLINE),
                                             _h(-22, 122, 48, (0, -0.3, 1), MIDLINE)], 0.3, first=0.45)))
    add(Score("STEP_BY_STEP", "chops_in_steps",
              path([_h(x, y, 32, FWD, MIDLINE) for x in (-6, -20, -34) for y in (124, 113)], 0.2, first=0.45)))
    add(Score("CONTINUE", "hand_rolls_forward", path(circle((-24, 118, 32), 6, "yz", 12, _h(0, 0, 0, (0, 0.2, 1), (0.6, 0.6, 0))),
                                                     0.14)))
    add(Score("AROUND", "index_circles", path(circle((-20, 140, 30), 7, "xz", 12, _h(0, 0, 0, (0, 1, 0.1), FACING, "point")),
                                              0.15)))
    add(Score("FAST", "quick_flicks",
              path([_h(-20, 120, 28, (0, 0.2, 1), MIDLINE), _h(-22, 122, 42, FWD, MIDLINE)] * 3, 0.12, first=0.35)))
    right = [_h(10, 136, 30, (0, -1, 0.15), (0, 0, -1), "point")]
    right = [right[0], right[0].moved((0, 3, 0)), right[0], right[0].moved((0, 3, 0)), right[0]]
    watch = _h(12, 116, 30, (-0.9, 0, 0.4), DOWNW, "relaxed")
    add(Score("TIME", "taps_the_wrist", _two_hands(right, [watch] * 5, 0.16, head=(0.2, 0, 0), first=0.6)))
    # --- saying yes, no, maybe ----------------------------------------------------------------
    add(Score("MAYBE", "palm_wobbles", path([_h(-20, 118, 32, FWD, p) for p in ((0, -1, 0), (-0.5, -1, 0), (0.5, -1, 0),
                                                                                (-0.5, -1, 0), (0.5, -1, 0), (0, -1, 0))],
                                            0.2, head=(0, 0, 0.08))))
    add(Score("MAYBE", "both_palms_wobble", path([_h(-20, 112, 32, FWD, p) for p in ((0, 1, 0), (-0.5, 1, 0), (0.5, 1, 0),
                                                                                     (-0.5, 1, 0), (0, 1, 0))],
                                                 0.22, head=(0, 0, 0.1)), sym=True))
    add(Score("EXACTLY", "precision_pinch", beat(_h(-18, 126, 32, (0.15, 0.7, 0.7), MIDLINE, "precision"), (0, -3, 2), n=2)))
    add(Score("IMPORTANT", "raised_index_beats", beat(_h(-22, 140, 26, (0, 1, 0.1), FACING, "point"), (0, -5, 2), n=2,
                                                      head=(0.05, 0, 0))))
    shrug = _h(-30, 104, 28, (-0.5, 0.05, 1), (-0.1, 1, 0))
    add(Score("I_DONT_KNOW", "shrug_palms_up",
              (Step(0.5, shrug, shrug=0.08), Step(0.3, shrug.moved((-3, 3, 0)), head=(0, 0, 0.12), shrug=0.25, hold=0.35),
               Step(0.3, shrug, shrug=0.05)), sym=True, variants=3))
    add(Score("NO", "palm_down_wipe", path([_h(-8, 114, 32, (0.35, 0, 1), DOWNW), _h(-42, 112, 28, (-0.45, 0, 1), DOWNW)],
                                           0.35, head=(0, -0.1, 0), first=0.45)))
    add(Score("NO", "both_palms_wipe_out", path([_h(-8, 116, 33, (0.3, 0, 1), DOWNW), _h(-45, 112, 28, (-0.45, 0, 1), DOWNW)],
                                                0.35, first=0.45), sym=True))
    not_me = _h(-18, 126, 20, (0, 1, 0.25), (0, 0.1, 1))
    add(Score("NOT_ME", "palms_out_at_chest",
              (Step(0.5, not_me, head=(-0.08, 0.12, 0), shrug=0.1), Step(0.3, not_me, head=(-0.08, -0.12, 0), shrug=0.1),
               Step(0.3, not_me.moved((0, 0, -2)), head=(-0.08, 0.12, 0), shrug=0.1, hold=0.3)), sym=True))
    add(Score("CUT", "chop_down", path([_h(-20, 140, 24, (0, 0.6, 0.8), MIDLINE), _h(-20, 110, 34, (0, -0.15, 1), MIDLINE)],
                                       0.18, first=0.5, hold=0.35)))
    add(Score("WAIT", "index_raised", beat(_h(-18, 134, 36, (0, 1, 0.15), FACING, "point"), (0, 0, 2), n=2)))
    add(Score("WAIT", "palm_held_out", beat(_h(-16, 124, 38, (0, 1, 0.2), (0, 0, 1)), (0, 0, -1.5), hold=0.6)))
    add(Score("QUIET", "index_to_lips", (Step(0.6, _h(-2, 141, 13, (0, 1, 0.05), MIDLINE, "point"), head=(0.05, 0, 0),
                                              hold=0.7),), contact=True))
    # --- giving, taking, moving ---------------------------------------------------------------
    add(Score("GIVE", "palm_up_offers", path([_h(-18, 112, 22, (0, 0.1, 1), UPW), _h(-20, 118, 46, (0, 0.1, 1), UPW)],
                                             0.5, first=0.45, hold=0.4)))
    add(Score("GIVE", "both_palms_offer", path([_h(-18, 112, 22, (-0.2, 0.1, 1), UPW), _h(-20, 118, 44, (-0.2, 0.1, 1), UPW)],
                                               0.5, first=0.45, hold=0.4), sym=True))
    add(Score("TAKE", "reach_grab_pull", path([_h(-20, 122, 46, FWD, DOWNW), _h(-20, 122, 46, FWD, DOWNW, "grip"),
                                               _h(-20, 116, 22, (0, 0.4, 1), MIDLINE, "fist")], 0.3, first=0.5, hold=0.3)))
    add(Score("PUSH", "both_palms_push",
              path([_h(-16, 126, 20, (0, 1, 0.2), FACING), _h(-16, 126, 46, (0, 1, 0.2), FACING)], 0.4, first=0.45, hold=0.3),
              sym=True, variants=3))
    add(Score("PULL", "reach_and_pull_in", path([_h(-16, 122, 46, FWD, DOWNW, "cup"), _h(-16, 122, 46, FWD, DOWNW, "grip"),
                                                 _h(-18, 118, 20, (0, 0.3, 1), MIDLINE, "fist")], 0.35, first=0.5),
              sym=True, variants=3))
    walk = [_h(-16, 124 - (i % 2), 26 + 4 * i, (0, -1, 0.15), (0, 0, -1), "walk_a" if i % 2 == 0 else "walk_b")
            for i in range(5)]
    add(Score("WALK", "fingers_walk_forward", path(walk, 0.2, head=(0.15, 0, 0))))
    a, b = _wheel(0.0), _wheel(25.0)
    c = _wheel(-25.0)
    add(Score("DRIVE", "steering_wheel", _two_hands([a[0], b[0], c[0], a[0]], [a[1], b[1], c[1], a[1]], 0.45)))
    # --- mind, feeling, body ------------------------------------------------------------------
    temple = _h(-11.8, 150.6, 2.8, (0.3, 0.9, 0.2), MIDLINE, "point", _OUT_ELBOW)
    add(Score("REMEMBER", "taps_the_temple", path([temple, temple.moved((0.6, 1.8, 0)), temple, temple.moved((0.6, 1.8, 0)),
                                                   temple], 0.15, first=0.55, hold=0.3), contact=True))
    add(Score("FORGET", "flicks_open_from_temple",
              (Step(0.55, replace(temple, shape="precision"), hold=0.2),
               Step(0.35, _h(-32, 150, 24, (-0.5, 0.7, 0.5), (-0.2, 0, 1), "five"), head=(0, -0.1, 0), hold=0.35)),
              contact=True))
    add(Score("CRAZY", "index_circles_at_temple",
              path(circle((-14, 150, 5), 3, "xz", 16, replace(temple, shape="point")), 0.12, head=(0, 0, 0.08)), contact=True))
    add(Score("HOPE", "palms_pressed_together", beat(_h(-2.5, 124, 24, (0, 0.75, 0.65), MIDLINE), (0, 2, 0),
                                                     head=(0.12, 0, 0), hold=0.4), sym=True, contact=True))
    heart = _h(-1, 124, 18, (1, 0.3, 0), (0, 0, -1))
    oath = _h(24, 142, 20, (0, 1, 0.1), FACING)
    add(Score("PROMISE", "hand_on_heart_other_raised", beat(heart, (0, 0, -1), left=oath, head=(0.05, 0, 0), hold=0.6),
              contact=True))
    add(Score("LOVE", "both_hands_on_heart", beat(_h(-10, 126, 17, (0.8, 0.5, 0), (0, 0, -1)), (0, 0, -1),
                                                  head=(0.1, 0, 0.1), hold=0.5), sym=True, contact=True))
    scared = _h(-14, 145, 30, (0, 1, 0.1), (0, 0.1, 1), "five")
    add(Score("SCARED", "hands_up_pull_back",
              (Step(0.35, scared, shrug=0.2), Step(0.3, scared.moved((0, 2, -10)), head=(-0.15, 0, 0), shrug=0.25, hold=0.5)),
              sym=True))
    add(Score("ANGRY", "fist_shakes", beat(_h(-18, 128, 30, (0, 0.7, 0.7), MIDLINE, "fist"), (0, -3, 0), n=3,
                                           head=(0.1, 0, 0))))
    add(Score("ANGRY", "both_fists_shake", beat(_h(-18, 124, 30, (0, 0.7, 0.7), MIDLINE, "fist"), (0, -3, 0), n=2,
                                                head=(0.1, 0, 0)), sym=True))
    hug_r = _h(13, 126, 16, (0.3, 0.5, -0.3), (0, 0, -1), "cup")
    hug_l = _h(-13, 119, 21, (-0.3, 0.5, -0.3), (0, 0, -1), "cup")
    add(Score("COLD", "arms_hug_shiver", tuple(Step(0.6 if i == 0 else 0.12, hug_r, hug_l, (0.12, 0, 0), 0.18 if i % 2 else 0.04)
                                               for i in range(7)), contact=True))
    fan = [_h(-14 + dx, 148, 24, (f, 1, 0.1), (0.6, 0, -0.8)) for dx, f in ((0, 0), (3, 0.45), (-3, -0.45)) * 2]
    add(Score("HOT", "fans_the_face", path(fan, 0.15, head=(-0.1, 0, 0))))
    add(Score("BOOM", "fists_burst_open", (Step(0.45, _h(-7, 124, 30, (0.2, 0.5, 1), MIDLINE, "fist"), hold=0.15),
                                           Step(0.25, _h(-36, 146, 30, (-0.5, 0.8, 0.4), (-0.3, 0, 1), "five"),
                                                head=(-0.1, 0, 0), hold=0.35)), sym=True, variants=3))
    # --- things -------------------------------------------------------------------------------
    add(Score("HEAR", "hand_cupped_behind_ear", (Step(0.55, _h(-14, 150, -3, (0, 1, -0.1), (0, 0, 1), "cup", _OUT_ELBOW),
                                                      head=(0, 0.25, 0), hold=0.8),), contact=True))
    add(Score("PHONE", "hand_as_phone", (Step(0.55, _h(-13, 158, 2, (0, -0.6, 0.8), MIDLINE, "phone"),
                                              head=(0, 0, 0.1), hold=0.9),), contact=True))
    rub = _h(-20, 124, 32, (0, 0.7, 0.7), (0, 0.7, -0.7), "rub_near")
    add(Score("MONEY", "thumb_rubs_fingers", path([rub.shaped("rub_near" if i % 2 == 0 else "rub_far") for i in range(7)],
                                                  0.15)))
    pen = [_h(-6 - 4 * i, 116 - 2 * (i % 2), 30, (0.2, -0.5, 0.85), MIDLINE, "precision") for i in range(5)]
    pad = _h(10, 112, 30, (-0.3, 0, 1), UPW)
    add(Score("WRITE", "writes_on_palm", _two_hands(pen, [pad] * 5, 0.16, head=(0.2, 0, 0), first=0.55)))
    keys_r = [_h(-12, 108 - 2 * (i % 2), 32, (0.1, -0.1, 1), DOWNW, "typing") for i in range(6)]
    keys_l = [_h(12, 106 + 2 * (i % 2), 32, (-0.1, -0.1, 1), DOWNW, "typing") for i in range(6)]
    add(Score("COMPUTER", "types_on_keyboard", _two_hands(keys_r, keys_l, 0.12, head=(0.2, 0, 0))))
    add(Score("BOOK", "hands_open_like_a_book", (Step(0.5, _h(-2.5, 115, 30, (0, 0.35, 1), MIDLINE)),
                                                 Step(0.45, _h(-9, 112, 30, (-0.15, 0.3, 1), (0.3, 1, 0)), head=(0.2, 0, 0),
                                                      hold=0.5)), sym=True, variants=3))
    add(Score("HOUSE", "fingertips_make_a_roof", (Step(0.6, _h(-12, 140, 30, (0.7, 0.7, 0), (0.7, -0.7, 0)), hold=0.2),
                                                  Step(0.5, _h(-22, 122, 30, (0, 1, 0.05), MIDLINE), hold=0.2)),
              sym=True, variants=3))
    ball = _h(-22, 128, 32, (0.6, 0.1, 0.8), (1, 0, 0.2), "cup")
    rolled = _h(-24, 124, 30, (0.6, -0.2, 0.8), (1, 0.3, 0.2), "cup")
    add(Score("WORLD", "hands_round_a_ball", (Step(0.55, ball), Step(0.4, rolled), Step(0.4, ball, hold=0.3)),
              sym=True, variants=3))
    add(Score("ZERO", "o_shape", beat(_h(-20, 134, 30, (0, 1, 0.2), MIDLINE, "zero"), (0, 2, 0), hold=0.4)))
    quote = _h(-24, 146, 24, (0, 1, 0.1), FACING, "two")
    add(Score("AIR_QUOTES", "fingers_hook_twice", path([quote, quote.shaped("quote_hook"), quote, quote.shaped("quote_hook")],
                                                       0.15, head=(0, 0, 0.08)), sym=True, variants=3))
    clap_open, clap_shut = _h(-16, 122, 30, (0.25, 0.45, 0.85), MIDLINE), _h(-3, 122, 31, (0.25, 0.45, 0.85), MIDLINE)
    add(Score("CLAP", "claps", path([clap_open, clap_shut, clap_open, clap_shut, clap_open, clap_shut], 0.13, first=0.45),
              sym=True, variants=3))
    return tuple(s)


SCORES: tuple[Score, ...] = _scores()


def score_drafts(skeleton: Skeleton) -> list[Draft]:
    poser = Poser(skeleton)
    out: list[Draft] = []
    for score in SCORES:
        one_hand = not score.sym and all(st.left is None for st in score.steps)
        for variant in VARIANTS[: score.variants]:
            motion = schedule(poser, perform(score, variant), meta={"name": score.type})
            hands = "right hand" if one_hand else "both hands"
            out.append(Draft(score.type, motion, "authored", f"authored:{score.name}", f"{hands}, {variant.name}",
                             "right" if one_hand else "both", asymmetric=not score.sym))
    return out
