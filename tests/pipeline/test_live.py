"""The live engine on real speech and the shipped models: frames in order and in time, words, units, bounded memory."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest

from gesticulate.audio.decode import DecodedAudio
from gesticulate.constants import FPS
from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.live import RATE, LiveConfig, LiveEngine, LiveRequest, LiveSession, Ring
from gesticulate.pipeline.synthesize import frames_for
from tests.pipeline.conftest import espeak

BIG = "I want to show you something really big."  # the retriever places 50_BIG on "big" (its start before the word)


def big_then_pause() -> np.ndarray:
    """BIG, then a second of silence (the pause tells the recogniser the last word is whole)."""
    return np.concatenate([espeak(BIG).samples, np.zeros(RATE, np.float32)])


def pcm(samples: np.ndarray) -> bytes:
    return (np.clip(samples, -1, 1) * 32767).round().astype("<i2").tobytes()


def run_session(session: LiveSession, audio: np.ndarray, chunk_s: float = 0.1) -> list[Any]:
    """Feed the audio in chunks, drawing whatever is ready after each (as the drawing thread would), then stop."""
    drawn = []
    step = int(chunk_s * RATE)
    for i in range(0, len(audio), step):
        session.feed(pcm(audio[i : i + step]))
        while session.can_draw():
            drawn.append(session.draw())
    session.stopping = True
    while session.can_draw():
        drawn.append(session.draw())
    return drawn


def test_ring_keeps_the_latest_rows_by_absolute_number() -> None:
    ring = Ring(5)
    ring.append(np.arange(3, dtype=np.float32))
    ring.append(np.arange(3, 7, dtype=np.float32))
    assert ring.total == 7 and ring.start == 2
    assert ring.get(0, 7).tolist() == [2, 3, 4, 5, 6]  # what is gone is clipped off
    assert ring.get(4, 6).tolist() == [4, 5]
    ring.append(np.arange(7, 20, dtype=np.float32))  # more than it holds at once
    assert ring.get(0, 20).tolist() == [15, 16, 17, 18, 19]


def test_frames_come_in_order_cover_the_audio_and_join(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    audio = speech.samples[: 4 * RATE]
    config = LiveConfig()
    session = LiveSession(synthesizer, LiveRequest("excited", seed=1, save=False), config)
    drawn = run_session(session, audio)
    gen = synthesizer.generator.cfg
    starts = [d.start for d in drawn]
    sizes = [d.motion.num_frames for d in drawn]
    # Contiguous from frame 0 to the frames that cover the audio, each draw at most one window's new frames.
    assert starts == list(np.cumsum([0, *sizes[:-1]]))
    assert sum(sizes) == frames_for(len(audio), RATE)
    assert max(sizes) <= gen.window - gen.seed_frames
    assert all(n >= config.min_hop_frames for n in sizes[:-1])  # only the last one (after stop) may be short
    root = np.concatenate([d.motion.root_positions for d in drawn])
    q = np.concatenate([d.motion.rotations for d in drawn])
    assert np.isfinite(root).all() and np.allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-4)
    # The ground path goes on across draws: no step at a boundary is far beyond the steps inside them.
    steps = np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=1)
    edges = np.cumsum(sizes)[:-1] - 1
    assert steps[edges].max() <= max(3 * np.percentile(steps, 99), 0.5)
    # It moves: the arms are not held still.
    assert np.abs(np.diff(q, axis=0)).mean() > 1e-4


def test_recognised_words_and_a_unit_that_can_still_start(synthesizer: Synthesizer) -> None:
    audio = big_then_pause()
    session = LiveSession(synthesizer, LiveRequest(save=False), LiveConfig(delay_s=6.0))
    session.feed(pcm(audio))
    session.analyse()  # the speech features, as the drawing thread reads them ahead; nothing drawn yet
    words, placed = session.hear()
    heard = [w.text for w in session.words]
    assert "big" in heard, heard
    assert placed and placed[0].type.lower().endswith("big")
    big = next(w for w in session.words if w.text == "big")
    assert all(0.0 <= p.start < big.start for p in placed)
    assert session.clips and session.clips[0].start == round(placed[0].start * FPS)
    assert words == session.words[: len(words)]


def test_a_unit_found_after_its_frames_were_drawn_is_left_out(synthesizer: Synthesizer) -> None:
    audio = big_then_pause()
    session = LiveSession(synthesizer, LiveRequest(save=False), LiveConfig())
    run_session(session, audio)  # every frame drawn before any word is known
    session.stopping = False
    session.heard_to = 0
    _, placed = session.hear()
    assert "big" in [w.text for w in session.words]
    assert placed == [] and session.clips == []


def test_silence_draws_rest_and_no_words(synthesizer: Synthesizer) -> None:
    session = LiveSession(synthesizer, LiveRequest(save=False), LiveConfig())
    drawn = run_session(session, np.zeros(3 * RATE, np.float32), chunk_s=0.5)
    assert sum(d.motion.num_frames for d in drawn) == 3 * int(FPS)
    assert session.hear() == ([], [])
    assert session.spans == []


def test_memory_is_bounded_over_a_long_session(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    session = LiveSession(synthesizer, LiveRequest(save=False), LiveConfig(norm_s=10.0, asr_window_s=5.0))
    sizes = None
    long_audio = np.tile(speech.samples, 4)[: 30 * RATE]  # half a minute of speech: every buffer wraps
    for i in range(0, len(long_audio), 4 * RATE):
        session.feed(pcm(long_audio[i : i + 4 * RATE]))
        while session.can_draw():
            session.draw()
        now = (session.audio._buf.nbytes, session.raw._buf.nbytes, session.joined._buf.nbytes, session.speaking._buf.nbytes)
        sizes = sizes or now
        assert now == sizes
        assert len(session.spans) < 60  # only the last norm_s seconds of voice activity
    assert session.drawn_to >= 29 * FPS


def test_the_engine_runs_sessions_side_by_side_and_ends_each(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    """Two sessions through the engine's threads: frames and words for each, then one ``end`` each; no thread left."""
    got: dict[str, list[tuple[str, dict[str, Any]]]] = {"a": [], "b": []}
    ended = threading.Event()
    before = threading.active_count()

    def emit(sid: str, kind: str, body: dict[str, Any]) -> None:
        got[sid].append((kind, body))
        if all(any(k == "end" for k, _ in msgs) for msgs in got.values()):
            ended.set()

    engine = LiveEngine(synthesizer, LiveConfig(), emit, lambda s: {"saved": False, "samples": s.samples})
    for sid in got:
        engine.open(sid, LiveRequest("calm", 0, False))
    audio = speech.samples[: 2 * RATE]
    t0 = time.monotonic()
    for i in range(0, len(audio), 1600):
        for sid in got:
            engine.feed(sid, pcm(audio[i : i + 1600]))
        time.sleep(max(0.0, t0 + (i + 1600) / RATE / 2 - time.monotonic()))  # twice real time
    for sid in got:
        engine.stop(sid)
    assert ended.wait(60)
    for msgs in got.values():
        kinds = [k for k, _ in msgs]
        assert kinds[-1] == "end" and kinds.count("end") == 1
        frames = [b for k, b in msgs if k == "frames"]
        assert sum(len(b["frames"]) for b in frames) == frames_for(len(audio), RATE)
        assert msgs[-1][1]["samples"] == len(audio)
    assert engine.sessions == 0
    engine.close()
    assert threading.active_count() <= before


@pytest.mark.parametrize("bad", [{"delay_s": 0.0}, {"steps": 0}, {"max_seconds": -1.0}])
def test_config_is_checked(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        LiveConfig(**bad)  # type: ignore[arg-type]


def test_a_held_pose_drawn_over_several_draws_moves_within_its_cap_and_never_jumps(
    synthesizer: Synthesizer, speech: DecodedAudio,
) -> None:
    """A keyed unit placed before the drawing starts: its hold spans several draws, so each draw counts the held
    joints' turn from a frame an earlier one drew (the session's ring of drawn frames)."""
    from gesticulate.blending.holds import HOLD_JOINTS, MAX_TURN_DEG, hold_joints
    from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply
    from gesticulate.pipeline.compose import place_clips
    from gesticulate.retrieval.inference import Placement

    lib, gen = synthesizer.library, synthesizer.generator
    start = 15
    clips = []
    for u in sorted(lib.units, key=lambda u: u.id):  # a keyed unit with a long hold, found as the pipeline finds it
        if u.source == "bandai" or not 2.0 < u.duration < 6.0:
            continue
        p = Placement(u.id, u.type, start / FPS, start / FPS + u.duration, 0, "w", 1.0)
        clips = place_clips([p], lib, gen, 10**6, synthesizer.seams.fade)
        hold = clips[0].hold
        if hold is not None and np.count_nonzero(hold[:, HOLD_JOINTS.index("RightArm")] > 0) >= 45:  # an arm holds
            break
    (clip,) = clips
    session = LiveSession(synthesizer, LiveRequest(save=False), LiveConfig())
    session.clips = [clip]
    drawn = run_session(session, speech.samples[: 7 * RATE])
    bounds = np.cumsum([d.motion.num_frames for d in drawn])
    at = clip.start + np.flatnonzero(np.any(clip.hold > 0, axis=1))
    assert ((bounds > at[0]) & (bounds < at[-1])).sum() >= 2, "the hold spans several draws"
    q = np.concatenate([d.motion.rotations for d in drawn])
    unit = lib.motion(clip.placement.unit).rotations
    joints = hold_joints(synthesizer.library.motion(clip.placement.unit).skeleton)
    turn = np.degrees(quat_angle(quat_multiply(quat_conjugate(unit[at - clip.start][:, joints]), q[at][:, joints])))
    assert turn.max() <= MAX_TURN_DEG + 0.5, "the keyed pose stays the gesture's"
    step = np.degrees(quat_angle(quat_multiply(quat_conjugate(q[:-1]), q[1:])))[:, joints].max(axis=1)
    assert np.median(step[at[:-1]]) * FPS > 2.0, "the held pose moves"
    inside = np.setdiff1d(at[:-1], bounds - 1)
    assert step[np.intersect1d(at[:-1], bounds - 1)].max() <= 3 * np.percentile(step[inside], 99) + 0.05
