"""The gestureBotDesignKit Labanotation scores, rendered onto the canonical skeleton.

A score is a list of keyframes; each gives, per body part, a direction (``forward``,
``left forward``, ..., ``place``) and a level (``high``, ``normal``, ``low``), and the
time (``time`` + ``dur``) at which the part arrives there. The ``elbow`` entry is where
the upper arm points, the ``wrist`` entry where the forearm points (from the performer's
point of view: ``left`` is the character's left, +X), the ``head`` entry where the face
turns. Directions are in the body frame, which here is the world frame: the body stands
still while the arms gesture.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.library.draft import Draft
from gesticulate.library.pose import ArmTarget, KeyPose, Poser, schedule, side_sign, unit
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

_HORIZONTAL = {
    "forward": (0.0, 1.0), "backward": (0.0, -1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0),
    "left forward": (1.0, 1.0), "right forward": (-1.0, 1.0), "left backward": (1.0, -1.0), "right backward": (-1.0, -1.0),
}
_LEVEL_DEGREES = {"high": 45.0, "normal": 0.0, "low": -45.0}
# A head follows its score direction only part of the way: a full 45 degree tilt reads as
# a caricature, people turn the head about half as far as the eyes.
HEAD_FOLLOW = 0.5
# Arms said to hang "place low" hang a little away from the body rather than through it.
HANG_ABDUCTION_DEG = 7.0

# Robot set-up scores with no meaning of their own, left out of the library.
NOT_GESTURES = frozenset({"dummy", "test", "initialize"})

TYPES = {
    "away": "AWAY", "away2": "AWAY", "away4": "AWAY", "bad": "BAD", "beat": "BEAT", "beat2": "BEAT", "beat3": "BEAT",
    "beat rotate": "BEAT", "big": "BIG", "big2": "BIG", "catch": "CATCH", "come": "COME", "come2": "COME",
    "confuse r": "CONFUSED", "contrast": "CONTRAST", "dance4": "DANCE", "deictic here": "DEICTIC_HERE",
    "deictic me l": "DEICTIC_ME", "deictic me rotate l": "DEICTIC_ME", "i4": "DEICTIC_ME",
    "deictic that h": "DEICTIC_THAT", "deictic that m": "DEICTIC_THAT", "deictic that rotate": "DEICTIC_THAT",
    "deictic there h": "DEICTIC_THERE", "deictic there m": "DEICTIC_THERE", "deictic there rotate": "DEICTIC_THERE",
    "deictic this": "DEICTIC_THIS", "deictic you d": "DEICTIC_YOU", "deictic you l": "DEICTIC_YOU",
    "deictic you r": "DEICTIC_YOU", "deictic you rotate": "DEICTIC_YOU", "dont like4": "DONT_LIKE", "drink4": "DRINK",
    "go": "GO", "good": "GOOD", "goodbye": "GOODBYE", "happy4": "HAPPY", "hello": "HELLO", "hello4": "HELLO",
    "help4": "HELP", "howareyou4": "HOW_ARE_YOU", "hungry": "HUNGRY", "interesting": "INTERESTING",
    "laugh head": "LAUGH", "lets go4": "LETS_GO", "look at": "LOOK_AT", "many": "MANY", "nice": "NICE", "nod": "NOD",
    "ok4": "OKAY", "open two arms": "OPEN_ARMS", "panic": "PANIC", "please4": "PLEASE", "question": "QUESTION",
    "quit": "QUIT", "relax hand": "RELAX", "robot d": "ROBOT_DANCE", "robot d move": "ROBOT_DANCE", "say": "SAY",
    "shake head": "SHAKE_HEAD", "sleepy": "SLEEPY", "sleepy4": "SLEEPY", "small": "SMALL", "sorry": "SORRY",
    "sorry2": "SORRY", "sorry3": "SORRY", "surprised": "SURPRISED", "thanks": "THANKS",
    "theme head down continue": "THEME_HEAD_DOWN", "theme head down end": "THEME_HEAD_DOWN",
    "theme head lean continue": "THEME_HEAD_LEAN", "theme head lean end": "THEME_HEAD_LEAN",
    "theme rotate continue": "THEME_ROTATE", "theme rotate end": "THEME_ROTATE",
    "theme still continue": "THEME_STILL", "theme still end": "THEME_STILL",
    "think d high l": "THINK", "think d high s": "THINK", "think d low l": "THINK", "think d low s": "THINK",
    "think l high l": "THINK", "think l high s": "THINK", "think l low l": "THINK", "think l low s": "THINK",
    "tired": "TIRED", "wave happily": "WAVE_HAPPILY", "weather": "WEATHER", "yawn": "YAWN", "youandme4": "YOU_AND_ME",
}


def direction(dir_name: str, level: str) -> Array:
    """A Labanotation direction and level as a unit vector in the body frame."""
    if dir_name == "place":
        return np.array([0.0, 1.0, 0.0]) if level == "high" else np.array([0.0, -1.0, 0.0])
    x, z = _HORIZONTAL[dir_name]
    h = unit(np.array([x, 0.0, z]))
    elev = np.radians(_LEVEL_DEGREES[level])
    return unit(np.array([h[0] * np.cos(elev), np.sin(elev), h[2] * np.cos(elev)]))


def head_turn(dir_name: str, level: str) -> tuple[float, float, float]:
    """Axis-angle (radians) turning the face from +Z towards the score's direction."""
    if dir_name == "place":
        return (0.0, 0.0, 0.0)
    x, z = _HORIZONTAL[dir_name]
    yaw = float(np.arctan2(x, z)) * HEAD_FOLLOW
    pitch = -np.radians(_LEVEL_DEGREES[level]) * HEAD_FOLLOW  # looking down turns about +X
    return (float(pitch), yaw, 0.0)


def _hang(side: str, d: Array) -> Array:
    """Straight down tilted a little outwards."""
    if d[1] > -0.999:
        return d
    a = np.radians(HANG_ABDUCTION_DEG)
    return np.array([side_sign(side) * np.sin(a), -np.cos(a), 0.0])


def arm_target(poser: Poser, side: str, elbow: dict, wrist: dict) -> ArmTarget:
    if (elbow["dir"], elbow["lvl"], wrist["dir"], wrist["lvl"]) == ("place", "low", "place", "low"):
        return poser.natural_rest(side)
    upper = _hang(side, direction(elbow["dir"], elbow["lvl"]))
    fore = _hang(side, direction(wrist["dir"], wrist["lvl"]))
    return ArmTarget(upper_dir=tuple(upper), fore_dir=tuple(fore), finger_dir=tuple(relaxed_fingers(side, fore)))


def relaxed_fingers(side: str, fore: Array) -> Array:
    """Where a relaxed hand points: along the forearm, but a forearm aimed across the body
    bends the wrist back so the fingers rise instead of crossing the other hand (the score's
    robot has short arms; ours would otherwise pass its hands through each other)."""
    s = side_sign(side)
    medial = max(0.0, -s * float(fore[0]))
    return unit(fore + np.array([s * 0.8 * medial, 0.5 * medial, 0.0]))


@dataclass(frozen=True)
class Score:
    name: str
    keyframes: list[dict]

    @property
    def type(self) -> str:
        return TYPES[self.name]


def read_scores(folder: Path) -> list[Score]:
    return [Score(p.stem, json.loads(p.read_text())) for p in sorted(folder.glob("*.json"))]


def key_poses(poser: Poser, score: Score, tempo: float = 1.0) -> list[tuple[float, float, KeyPose]]:
    """``(start, duration, pose)`` per keyframe; the pose is reached at start + duration.

    ``tempo`` below 1 performs the score more slowly (times divided by it)."""
    out = []
    for k in score.keyframes:
        arms = {side: arm_target(poser, side, k[f"{p}elbow"], k[f"{p}wrist"]) for side, p in (("Left", "l"), ("Right", "r"))}
        pose = KeyPose(arms=arms, head=head_turn(k["head"]["dir"], k["head"]["lvl"]))
        dur = max(float(k[part]["dur"]) for part in ("head", "lelbow", "lwrist", "relbow", "rwrist"))
        out.append((float(k["time"]) / tempo, dur / tempo, pose))
    return out


def score_side(score: Score) -> str:
    """Which arms the score moves away from hanging: "left", "right", "both" or "none"."""
    moved = {"l": False, "r": False}
    for k in score.keyframes:
        for p in moved:
            if any((k[f"{p}{seg}"]["dir"], k[f"{p}{seg}"]["lvl"]) != ("place", "low") for seg in ("elbow", "wrist")):
                moved[p] = True
    if moved["l"] and moved["r"]:
        return "both"
    return "left" if moved["l"] else "right" if moved["r"] else "none"


def is_symmetric(score: Score) -> bool:
    """Left and right entries mirror each other in every keyframe (and the head faces ahead)."""
    swap = {"left": "right", "right": "left", "left forward": "right forward", "right forward": "left forward",
            "left backward": "right backward", "right backward": "left backward"}
    for k in score.keyframes:
        if k["head"]["dir"] not in ("forward", "place"):
            return False
        for seg in ("elbow", "wrist"):
            left, right = k[f"l{seg}"], k[f"r{seg}"]
            if (swap.get(left["dir"], left["dir"]), left["lvl"]) != (right["dir"], right["lvl"]):
                return False
    return True


# Each score as written and a quicker performance of it: the same meaning at another speed. Quicker, not slower:
# the scores as written already move the wrist slower than conversational capture and last 4.7 s at the median,
# and a slower variant (0.7x, 6 s) blocked the words after it from their own gestures.
TEMPI = ((1.0, "as scored"), (1.3, "quicker, 1.3x tempo"))


def labanotation_drafts(skeleton: Skeleton, folder: Path) -> list[Draft]:
    poser = Poser(skeleton)
    out = []
    for score in read_scores(folder):
        if score.name in NOT_GESTURES:
            continue
        side = score_side(score)
        for tempo, label in TEMPI:
            motion = schedule(poser, key_poses(poser, score, tempo), meta={"name": score.name})
            out.append(Draft(score.type, motion, "labanotation", f"labanotation/{score.name}.json",
                             f"score '{score.name}', {label}", side, asymmetric=not is_symmetric(score)))
    return out
