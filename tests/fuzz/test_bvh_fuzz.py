"""parse_bvh on generated valid files (exact values, round trip through format_bvh) and on damaged ones.

A damaged file must either parse to finite data or raise BvhError; any other exception, or a hang, is a bug.
Runs are derandomized and keep no example database, so every run (and CI) tries the same inputs.
"""

from __future__ import annotations

import contextlib
import re
from dataclasses import dataclass, field

import numpy as np
from hypothesis import event, example, given
from hypothesis import strategies as st

from gesticulate.formats.bvh import MAX_DEPTH, Bvh, BvhError, format_bvh, parse_bvh
from gesticulate.motion.rotations import quat_to_matrix
from tests.fuzz.settings import fuzz_settings

ROTATIONS = ("Xrotation", "Yrotation", "Zrotation")
POSITIONS = ("Xposition", "Yposition", "Zposition")
ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


@dataclass
class Doc:
    """A generated BVH file and what a correct reader must find in it."""

    text: str
    names: list[str] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)
    offsets: list[list[float]] = field(default_factory=list)
    channels: list[tuple[str, ...]] = field(default_factory=list)
    end_sites: dict[int, list[float]] = field(default_factory=dict)
    frame_time: float = 0.0
    values: list[list[float]] = field(default_factory=list)


SEPARATORS = (" ", "\t", "  ", " \t ", "\t\t")
FLOAT_FORMATS = ("{:.6f}", "{!r}", "{:g}", "{:e}", "{:.2f}", "{:+.4f}", "{:.0f}", "{:.3E}")
OFFSET = st.floats(-100, 100)
NAME = st.text(st.characters(categories=("L",), include_characters="-.:"), max_size=6)  # + "_<index>": unique
CHANNEL_ORDER = st.permutations(ROTATIONS + POSITIONS)
SEED = st.integers(0, 2**32 - 1)


def frame_numbers(rng: np.random.Generator, scale: np.ndarray) -> np.ndarray:
    """One frame's values within +-scale, with the edge values a drawn float would often hit."""
    values = rng.uniform(-scale, scale)
    special = rng.random(len(scale)) < 0.1
    values[special] = rng.choice([0.0, -0.0, 1.0, 1e-9, 90.0, -90.0, 180.0], size=int(special.sum()))
    return values


@st.composite
def bvh_documents(draw: st.DrawFn) -> Doc:
    """A valid BVH file: 1-20 joints in any tree, 1-6 channels in any order, End Sites, 0-20 frames, any layout.

    Hypothesis draws the structure and the offsets; the layout (whitespace, keyword case, number formats) and
    the frame values come from a drawn seed, since drawing each of up to 2400 values makes a run ten times slower.
    """
    rng = np.random.default_rng(draw(SEED))
    eol = str(rng.choice(["\n", "\r\n"]))
    indent = str(rng.choice(["\t", "  ", " ", "", "\t "]))
    lines: list[str] = []

    def pick(options: tuple[str, ...] | list[str]) -> str:
        return options[int(rng.integers(len(options)))]

    def line(depth: int, *tokens: str) -> None:
        text = indent * depth + "".join((pick(SEPARATORS) if i else "") + tok for i, tok in enumerate(tokens))
        lines.append(text + pick(["", "", " ", "\t"]))
        if rng.random() < 0.1:
            lines.append(pick(["", " ", "\t"]))  # stray blank line

    def keyword(word: str) -> str:
        return pick([word, word.upper(), word.lower()])

    def number(value: float) -> str:
        return pick(FLOAT_FORMATS).format(value)

    n_joints = draw(st.integers(1, 20))
    # Joints are drawn in depth-first order: each one's parent lies on the path to the joint before it.
    parents = [-1]
    path = [0]
    for j in range(1, n_joints):
        parent = draw(st.sampled_from(path))
        path = [*path[: path.index(parent) + 1], j]
        parents.append(parent)
    children = {j: [k for k in range(n_joints) if parents[k] == j] for j in range(n_joints)}
    doc = Doc(text="", names=[f"{draw(NAME)}_{j}" for j in range(n_joints)], parents=parents)

    def write(j: int, depth: int) -> None:
        line(depth, keyword("Root" if j == 0 else "Joint"), doc.names[j])
        line(depth, "{")
        offset = [number(draw(OFFSET)) for _ in range(3)]
        doc.offsets.append([float(v) for v in offset])
        line(depth + 1, keyword("Offset"), *offset)
        chans = tuple(draw(CHANNEL_ORDER)[: draw(st.integers(1, 6))])
        doc.channels.append(chans)
        line(depth + 1, keyword("Channels"), str(len(chans)), *chans)
        for kid in children[j]:
            write(kid, depth + 1)
        if not children[j] and draw(st.booleans()):
            tip = [number(draw(OFFSET)) for _ in range(3)]
            doc.end_sites[j] = [float(v) for v in tip]
            line(depth + 1, keyword("End"), keyword("Site"))
            line(depth + 1, "{")
            line(depth + 2, keyword("Offset"), *tip)
            line(depth + 1, "}")
        line(depth, "}")

    line(0, keyword("Hierarchy"))
    write(0, 0)
    n_frames = draw(st.integers(0, 20))
    frame_time = pick(["{:.8f}", "{!r}", "{:.6g}"]).format(draw(st.floats(1e-3, 1.0)))
    doc.frame_time = float(frame_time)
    lines.append("MOTION")
    line(0, pick(["Frames:", "FRAMES:", "frames:"]), str(n_frames))
    line(0, "Frame", "Time:", frame_time)
    scale = np.array([720.0 if c in ROTATIONS else 1000.0 for chans in doc.channels for c in chans])
    for _ in range(n_frames):
        row = [number(v) for v in frame_numbers(rng, scale).tolist()]
        doc.values.append([float(v) for v in row])
        lines.append(pick(SEPARATORS).join(row) + pick(["", "", " ", eol]))
    doc.text = eol.join(lines) + pick(["", eol, eol + eol])
    return doc


def axis_matrix(channel: str, degrees: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotation about one axis, written out here so the reader's quaternions are checked independently."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[channel[0]]
    m = np.broadcast_to(np.eye(3), (len(a), 3, 3)).copy()
    m[:, i, i], m[:, i, j], m[:, j, i], m[:, j, j] = c, -s, s, c
    return m


ZERO_FRAMES = Doc(
    "HIERARCHY\nROOT hips\n{\n\tOFFSET 1 2 3\n\tCHANNELS 1 Yrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.04\n",
    ["hips"], [-1], [[1.0, 2.0, 3.0]], [("Yrotation",)], {}, 0.04, [],
)


@fuzz_settings(150)
@given(doc=bvh_documents(), order=st.sampled_from(ORDERS))
@example(doc=ZERO_FRAMES, order="ZXY")  # Found by this test: format_bvh could not write a motion of 0 frames
def test_valid_files_parse_exactly_and_round_trip(doc: Doc, order: str) -> None:
    bvh = parse_bvh(doc.text)
    sk = bvh.skeleton
    assert list(sk.names) == doc.names and list(sk.parents) == doc.parents
    np.testing.assert_array_equal(sk.offsets, doc.offsets)
    assert list(bvh.channels) == doc.channels
    assert {j: list(v) for j, v in sk.end_sites.items()} == doc.end_sites
    assert bvh.frame_time == doc.frame_time
    n_values = sum(len(c) for c in doc.channels)
    np.testing.assert_array_equal(bvh.values, np.array(doc.values, dtype=np.float64).reshape(-1, n_values))

    # Rotation channels compose in the order they are listed.
    local = quat_to_matrix(bvh.local_rotations())
    start = 0
    for j, chans in enumerate(doc.channels):
        expected = np.broadcast_to(np.eye(3), (bvh.num_frames, 3, 3))
        for k, c in enumerate(chans):
            if c in ROTATIONS:
                expected = expected @ axis_matrix(c, bvh.values[:, start + k])
        np.testing.assert_allclose(local[:, j], expected, atol=1e-9)
        start += len(chans)

    motion = bvh.to_motion()
    if all(not set(c) & set(POSITIONS) for c in doc.channels[1:]):
        # Only the root moves: the reader's own forward kinematics and Motion's must agree.
        np.testing.assert_allclose(bvh.global_transforms()[0], motion.positions(), atol=1e-6)

    back = parse_bvh(format_bvh(motion, rotation_order=order)).to_motion()
    assert back.skeleton.names == motion.skeleton.names and back.skeleton.parents == motion.skeleton.parents
    np.testing.assert_allclose(back.skeleton.offsets[1:], motion.skeleton.offsets[1:], atol=1e-6)
    for j in range(sk.num_joints):
        if not sk.children(j):
            np.testing.assert_allclose(back.skeleton.end_sites[j], sk.end_sites.get(j, np.zeros(3)), atol=1e-6)
    assert abs(back.fps / motion.fps - 1) < 1e-5
    np.testing.assert_allclose(back.root_positions, motion.root_positions, atol=1e-5)
    np.testing.assert_allclose(quat_to_matrix(back.rotations), quat_to_matrix(motion.rotations), atol=1e-6)
    np.testing.assert_allclose(back.positions(), motion.positions(), atol=1e-3)


def check_parsed(bvh: Bvh) -> None:
    """What a parse that succeeds promises: finite numbers, consistent shapes, a usable motion."""
    sk = bvh.skeleton
    assert sk.num_joints >= 1 and len(bvh.channels) == sk.num_joints
    assert np.all(np.isfinite(sk.offsets)) and all(np.all(np.isfinite(v)) for v in sk.end_sites.values())
    assert np.isfinite(bvh.frame_time) and bvh.frame_time > 0 and np.isfinite(bvh.fps)
    assert bvh.values.shape == (bvh.num_frames, sum(len(c) for c in bvh.channels))
    assert np.all(np.isfinite(bvh.values))
    motion = bvh.to_motion()
    assert np.all(np.isfinite(motion.rotations))
    np.testing.assert_allclose(np.linalg.norm(motion.rotations, axis=-1), 1.0, atol=1e-9)


def parse_or_reject(text: str) -> None:
    try:
        bvh = parse_bvh(text)
    except BvhError as e:
        event("rejected", re.sub(r"[0-9]+", "N", str(e).split("'")[0]))
    else:
        event("parsed")
        check_parsed(bvh)


STRANGE_NUMBERS = (
    "nan", "NaN", "-inf", "inf", "Infinity", "1e309", "-1e400", "1e308", "5e-324", "1e-320", "0", "-0", "+0.",
    "1_000", "0x10", "1e", ".", "-", "9" * 400, "9" * 5000, "²", "٣", "1,5", "",
)


@st.composite
def mutated(draw: st.DrawFn) -> str:
    """A valid file damaged the ways uploads and hand edits damage them."""
    text = draw(bvh_documents()).text
    for _ in range(draw(st.integers(1, 3))):
        if not text:
            break
        kind = draw(st.sampled_from(["flip", "truncate", "delete", "duplicate", "number", "count", "splice"]))
        if kind == "flip":  # a flipped byte, read back the way read_bvh reads files
            raw = bytearray(text.encode())
            at = draw(st.integers(0, len(raw) - 1))
            raw[at] ^= 1 << draw(st.integers(0, 7))
            text = raw.decode("utf-8", errors="replace")
        elif kind == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif kind in ("delete", "duplicate", "number"):
            toks = text.split(" ")
            at = draw(st.integers(0, len(toks) - 1))
            if kind == "delete":
                del toks[at]
            elif kind == "duplicate":
                toks.insert(at, toks[at])
            else:
                toks[at] = draw(st.sampled_from(STRANGE_NUMBERS))
            text = " ".join(toks)
        elif kind == "count":  # a CHANNELS count that does not match the names after it
            text = text.replace("Channels", "CHANNELS").replace("channels", "CHANNELS")
            parts = text.split("CHANNELS")
            if len(parts) > 1:
                at = draw(st.integers(1, len(parts) - 1))
                rest = parts[at].lstrip(" \t").partition(" ")[2]
                parts[at] = " " + draw(st.sampled_from(["0", "2", "5", "6", "7", "10", "-1", "3.0"])) + " " + rest
                text = "CHANNELS".join(parts)
        else:  # a piece of the file pasted somewhere else in it
            a, b = sorted((draw(st.integers(0, len(text))), draw(st.integers(0, len(text)))))
            at = draw(st.integers(0, len(text)))
            text = text[:at] + text[a:b] + text[at:]
    return text


def nested(depth: int) -> str:
    joints = "".join(f"JOINT j{i}\n{{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n" for i in range(depth))
    closing = "}\n" * (depth + 1)
    return f"HIERARCHY\nROOT r\n{{\nOFFSET 0 0 0\n{joints}{closing}MOTION\nFrames: 1\nFrame Time: 0.1\n{'0 ' * depth}\n"


ONE_JOINT = "HIERARCHY\nROOT a\n{{\nOFFSET 0 0 0\n{channels}\n}}\nMOTION\nFrames: {frames}\nFrame Time: {time}\n{data}\n"


@fuzz_settings(300)
@given(text=mutated())
# Found by this test, each raised something other than BvhError or hung before the fix:
@example(ONE_JOINT.format(channels="CHANNELS ² Xrotation", frames=1, time=0.1, data="1"))  # ValueError from int('²')
@example(ONE_JOINT.format(channels="CHANNELS 1 Xrotation", frames=1, time="5e-324", data="1"))  # fps was inf
@example(ONE_JOINT.format(channels="CHANNELS " + "9" * 5000, frames=1, time=0.1, data="1"))  # ValueError: int() digit limit
@example(ONE_JOINT.format(channels="", frames=10**12, time=0.1, data=""))  # 10**12 empty frames: MemoryError in to_motion
@example(nested(2000))  # past Python's recursion limit: RecursionError
def test_damaged_files_parse_or_raise_bvh_error(text: str) -> None:
    parse_or_reject(text)


def test_nesting_up_to_the_limit_is_read() -> None:
    bvh = parse_bvh(nested(MAX_DEPTH))
    assert bvh.skeleton.num_joints == MAX_DEPTH + 1
    check_parsed(bvh)
    parse_bvh(format_bvh(bvh.to_motion()))


BVH_WORDS = (
    "HIERARCHY", "ROOT", "JOINT", "End", "Site", "OFFSET", "CHANNELS", "{", "}", "MOTION", "Frames:", "Frame", "Time:",
    *ROTATIONS, *POSITIONS, "0", "1", "3", "6", "0.5", "-2e3", "nan", "a", "b",
)


SOUP_SEPARATORS = (" ", "\n", "\r\n", "\t", "\n\n", "\x0b", "\u2028")


@st.composite
def token_soup(draw: st.DrawFn) -> str:
    """BVH words in any order: gets past the first checks far more often than random characters do."""
    def soup(size: int) -> str:
        words = draw(st.lists(st.sampled_from(BVH_WORDS), max_size=size))
        seps = draw(st.lists(st.sampled_from(SOUP_SEPARATORS), min_size=len(words), max_size=len(words)))
        return "".join(w + s for w, s in zip(words, seps, strict=True))

    return f"HIERARCHY\nROOT r\n{{\n{soup(100)}\nMOTION\n{soup(40)}"


@fuzz_settings(300)
@given(
    text=st.one_of(
        st.text(max_size=2000),
        st.binary(max_size=2000).map(lambda b: b.decode("utf-8", errors="replace")),
        token_soup(),
    )
)
# 100 000 blank lines: splitting off MOTION with a regex was quadratic, 40 s here and hours at a few MB.
@example(" \n" * 100_000)
def test_random_text_parses_or_raises_bvh_error(text: str) -> None:
    parse_or_reject(text)


def test_the_quadratic_regression_stays_fast() -> None:
    """100 000 blank lines once took 40 s (a quadratic regex); linear now, milliseconds."""
    import time

    t0 = time.perf_counter()
    with contextlib.suppress(BvhError):
        parse_bvh(" \n" * 100_000)
    assert time.perf_counter() - t0 < 5.0
