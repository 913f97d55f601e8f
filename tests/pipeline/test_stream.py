"""Streamed takes: the same take as the batch run outside the seams, published in pieces that are the finished frames."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time

import jsonschema
import numpy as np
import pytest
from numpy.typing import NDArray

from gesticulate.audio.decode import DecodedAudio
from gesticulate.audio.features import audio_features
from gesticulate.blending.clips import held_mask, known_frames
from gesticulate.blending.resample import seam_regions
from gesticulate.blending.seams import SeamConfig, join_seams
from gesticulate.constants import FPS
from gesticulate.paths import REPO_ROOT
from gesticulate.pipeline import SynthesisError, SynthesisRequest, SynthesisResult, Synthesizer
from gesticulate.pipeline.compose import generate_around, place_clips
from gesticulate.pipeline.conditions import build_conditions, speech_frames
from gesticulate.pipeline.pauses import rest_weights, settle_pauses
from gesticulate.pipeline.stream import (
    LEAD_S,
    LEAD_SLACK,
    RAMP,
    SETTLE_MARGIN,
    FeatureTrack,
    Piece,
    _Stream,
    stream_chunks,
    synthesize_streamed,
)
from gesticulate.retrieval.inference import Placement
from gesticulate.transcript.vad import cut_points, plan_chunks

from .conftest import espeak

TEXT = ("Hello everyone, thank you for coming. Let me count: one, two, three. I am very happy to see you. "
        "Please raise your hand if you have a question, and I will come to you.")


@pytest.fixture(scope="module")
def long_speech() -> DecodedAudio:
    return espeak(TEXT)


def seam_frames(synth: Synthesizer, result: SynthesisResult) -> NDArray[np.bool_]:
    """Frames a streamed take may differ in: the seams eq. 26 redraws, and where pauses settle, the second around them."""
    n = result.motion.num_frames
    clips = place_clips(result.placements, synth.library, synth.generator, n, synth.seams.fade)
    redrawn = np.zeros(n, bool)
    for r in seam_regions(clips):
        redrawn[max(0, r.start) : min(n, r.stop)] = True
    settling = rest_weights(speech_frames(result.words, n, FPS), FPS) > 0
    near = np.convolve(redrawn, np.ones(2 * SETTLE_MARGIN + 1), mode="same") > 0
    return redrawn | (near & settling)


def test_streamed_take_is_the_batch_take_outside_the_seams(synthesizer: Synthesizer, long_speech: DecodedAudio) -> None:
    request = SynthesisRequest(transcript=TEXT, seed=5)
    batch = synthesizer.synthesize(long_speech, request)
    streamed = synthesizer_stream(synthesizer, long_speech, request)[0]
    assert streamed.motion.num_frames == batch.motion.num_frames
    assert streamed.placements == batch.placements and streamed.placements, "the same units, placed the same"
    assert [w.text for w in streamed.words] == [w.text for w in batch.words]
    same = ~seam_frames(synthesizer, batch)
    assert same.mean() > 0.4, "most frames lie away from the seams"
    np.testing.assert_allclose(streamed.motion.rotations[same], batch.motion.rotations[same], atol=1e-4)
    np.testing.assert_allclose(streamed.motion.root_positions[same, 1], batch.motion.root_positions[same, 1], atol=1e-3)
    # The ground path is integrated: after a redrawn seam it may be offset, its steps are the same.
    steps = np.diff(streamed.motion.root_positions[:, [0, 2]], axis=0), np.diff(batch.motion.root_positions[:, [0, 2]], axis=0)
    both = same[1:] & same[:-1]
    np.testing.assert_allclose(steps[0][both], steps[1][both], atol=1e-3)
    # And the seams were joined: the streamed motion differs from the batch one somewhere inside them.
    assert np.abs(streamed.motion.rotations[~same] - batch.motion.rotations[~same]).max() > 1e-3


@pytest.mark.parametrize("drawn_into", ["core", "fade-out"])
def test_a_unit_drawn_in_part_when_it_opens_is_joined_as_the_batch_run_joins_it(
    synthesizer: Synthesizer, long_speech: DecodedAudio, drawn_into: str,
) -> None:
    """A unit whose opening seam is ready before the windows have drawn all of it (the stream joins seams after
    every window while the page is hungry) must still be closed, and leaned, as the batch run does it.

    The unit is placed here, not retrieved, so the case does not hang on which retrieval model is shipped. Without
    eq. 26 nothing is drawn twice, so the stream's joined motion is the batch run's at every frame."""
    synth = dataclasses.replace(synthesizer, seams=SeamConfig(fade=synthesizer.seams.fade, resample=False))
    gen, fade = synth.generator, synth.seams.fade
    step = gen.cfg.window - gen.cfg.seed_frames
    n = math.ceil(long_speech.duration * FPS - 1e-6)
    unit = min((u for u in synth.library.units if u.fps == FPS and step < u.frames < 2 * step), key=lambda u: u.id)
    # The second window's last frame falls inside the unit's core, or inside its fade-out.
    edge = 2 * step
    start = edge - unit.frames + (fade + 20 if drawn_into == "core" else fade // 2)
    assert fade <= start and start + unit.frames < n
    heard = synth.transcribe(long_speech, TEXT)
    words = heard.english_words()
    placement = Placement(unit.id, unit.type, start / FPS, (start + unit.frames) / FPS, 0, words[0].text, 1.0)
    clips = place_clips([placement], synth.library, gen, n, fade)
    assert len(clips) == 1 and clips[0].start == start and clips[0].fade_out == fade
    request = SynthesisRequest(seed=4, steps=6)

    run = _Stream(synth, request, n, FeatureTrack(long_speech.samples, n), lambda p: None, None)
    try:
        run.words, run.spoken, run.horizon = words, heard.words, math.inf
        run.features.wait(n)
        run.clips = list(clips)  # the run replaces a unit by its joined clip in its own list
        run.known[:n], run.mask[:n] = known_frames(clips, n, gen.feature_dim, run.channels, run.free)
        cond = run.conditions()
        opened_at: list[int] = []
        while run.can_draw(n):  # as ``advance`` runs while the page is hungry: seams joined after every window
            run.draw(cond)
            run.join(cond)
            if (run.opened or run.seamed) and not opened_at:
                opened_at.append(run.generated)
        run.join(cond)
    finally:
        run.features.close()
    clip = clips[0]
    assert opened_at == [edge], "the opening seam is joined when the second window is drawn"
    lo, hi = (clip.core[0], clip.core[1]) if drawn_into == "core" else (clip.core[1], clip.stop)
    assert lo < edge < hi, "the unit is drawn only in part then"
    assert run.seamed == 1 and not run.opened, "both seams joined in the end"

    feats = audio_features(long_speech.samples, long_speech.sample_rate, FPS, n)
    batch_cond, _ = build_conditions(feats, words, "", None, synth.encoder, FPS)
    seed = gen.seed_features(None)
    rng = np.random.default_rng(request.seed)
    generated, joined_clips = generate_around(gen, batch_cond, clips, n, seed, request.steps or 0, rng)
    batch = join_seams(gen, batch_cond, generated, joined_clips, seed, rng, synth.seams)
    np.testing.assert_allclose(run.joined[:n], batch, atol=1e-5)


def test_published_frames_are_final_while_the_words_come_in_chunk_by_chunk(
    synthesizer: Synthesizer, long_speech: DecodedAudio,
) -> None:
    """Every frame goes out only once nothing can change it: what was published while the words were still coming
    (the pieces are published through speech, up to the edge of what is final) is what the finished motion settles to.

    The words are revealed chunk by chunk as the recogniser would hear them, after a first short chunk (2.5 s, too
    little for the first window: its edge lies before frame 0)."""
    heard = synthesizer.transcribe(long_speech, TEXT)
    words, spoken = heard.english_words(), heard.words
    chunks = stream_chunks(long_speech.samples, long_speech.sample_rate)
    assert len(chunks) >= 2
    n = math.ceil(long_speech.duration * FPS - 1e-6)
    published: list[tuple[int, int]] = []
    run = _Stream(synthesizer, SynthesisRequest(seed=3), n, FeatureTrack(long_speech.samples, n),
                  lambda p: published.append((p.start, p.start + p.motion.num_frames)), None)
    try:
        for later in [2.5, *(c.start / long_speech.sample_rate for c in chunks[1:])]:
            run.words = [w for w in words if w.start < later]
            run.spoken = [w for w in spoken if w.start < later]
            run.horizon = later
            run.advance()
            assert run.published <= run.generated, "nothing is published before it is drawn"
        assert published and published[0][0] == 0
        run.words, run.spoken, run.horizon = words, spoken, math.inf
        run.advance(final=True)
    finally:
        run.features.close()
    assert len(published) >= 2 and published[0][1] < n, "pieces went out before the last words were known"
    finished = settle_pauses(run.joined[:n], speech_frames(run.spoken, n, FPS), held_mask(run.clips, n), FPS)
    np.testing.assert_allclose(run.final, finished, atol=1e-5)


def synthesizer_stream(
    synth: Synthesizer, audio: DecodedAudio, request: SynthesisRequest,
) -> tuple[SynthesisResult, list[tuple[float, Piece]]]:
    pieces: list[tuple[float, Piece]] = []
    result = synthesize_streamed(synth, audio, request, lambda p: pieces.append((time.perf_counter(), p)))
    return result, pieces


def test_pieces_laid_end_to_end_are_the_finished_take(synthesizer: Synthesizer, long_speech: DecodedAudio) -> None:
    t0 = time.perf_counter()
    result, pieces = synthesizer_stream(synthesizer, long_speech, SynthesisRequest(style="calm", seed=2))
    done = time.perf_counter()
    n = result.motion.num_frames
    assert n == math.ceil(long_speech.duration * 30 - 1e-6)
    assert len(pieces) >= 3, "a 12 s take comes in several pieces"
    assert [p.index for _, p in pieces] == list(range(len(pieces)))
    starts = [p.start for _, p in pieces]
    assert starts[0] == 0 and all(p.total == n for _, p in pieces)
    assert all(a.start + a.motion.num_frames == b.start for (_, a), (_, b) in itertools.pairwise(pieces))
    assert pieces[-1][1].start + pieces[-1][1].motion.num_frames == n
    doc = result.document()
    frames = [f for _, p in pieces for f in json.loads(json.dumps(p.document()))["frames"]]
    assert frames == doc["frames"], "the pieces are the finished take's frames exactly"
    assert pieces[0][0] - t0 < 0.8 * (done - t0), "the first piece comes well before the take is finished"
    schema = json.loads((REPO_ROOT / "shared" / "motion.schema.json").read_text())
    jsonschema.validate(doc, schema)
    assert doc["meta"]["streamed"] is True and result.gamma is not None
    first = pieces[0][1].document()
    assert first["start"] == 0 and first["total"] == n and first["joints"] == doc["joints"] and first["fps"] == 30


def bursts(spans: list[tuple[float, float]], total: float, rate: int) -> NDArray[np.float32]:
    """Speech-like tone bursts over a faint noise floor."""
    t = np.arange(round(total * rate)) / rate
    x = np.random.default_rng(1).normal(0, 1e-3, len(t))
    for a, b in spans:
        on = (t >= a) & (t < b)
        x[on] += 0.3 * np.sin(2 * np.pi * 220 * t[on]) * (1 + 0.5 * np.sin(2 * np.pi * 4 * t[on]))
    return x.astype(np.float32)


def test_the_first_chunk_ends_at_the_first_pause_after_the_lead(long_speech: DecodedAudio) -> None:
    x, rate = long_speech.samples, long_speech.sample_rate
    planned = plan_chunks(x, rate)
    chunks = stream_chunks(x, rate)
    assert chunks[0].start == planned[0].start and chunks[-1].end == planned[-1].end
    assert all(a.end == b.start for a, b in itertools.pairwise(chunks)), "contiguous: every word is in one chunk"
    pauses = [c for c in cut_points(x, rate) if c >= LEAD_S * rate]
    assert chunks[0].end == pauses[0], "the first pause after the lead"
    assert chunks[0].end / rate <= LEAD_S * LEAD_SLACK
    assert {c.end for c in chunks[:-1]} <= set(cut_points(x, rate)) | {c.end for c in planned}, "every cut in a pause"


def test_later_chunks_grow_with_the_speech_before_them() -> None:
    rate = 16000
    # A phrase every 1.5 s for 100 s: pauses everywhere, so only the limits decide.
    x = bursts([(t, t + 1.2) for t in np.arange(0.5, 100.0, 1.5)], 101.0, rate)
    chunks = stream_chunks(x, rate, lead_s=4.0, join_s=20.0)
    start = chunks[0].start
    spans = [(c.end - c.start) / rate for c in chunks]
    for c, span in zip(chunks[1:-1], spans[1:-1], strict=True):
        assert span <= min(20.0, max(4.0, RAMP * (c.start - start) / rate)) + 1e-9
        assert span >= min(20.0, max(4.0, RAMP * (c.start - start) / rate)) - 1.5, "as long as the limit allows"
    assert spans[1] < 12.0 < max(spans) and max(spans) <= 20.0
    assert len(chunks) < 10, "few Whisper calls: each costs its encoder pass"


def test_speech_without_a_pause_is_cut_at_its_quietest_frame() -> None:
    rate = 16000
    x = bursts([(0.2, 30.0)], 30.5, rate)
    x[round(7.4 * rate) : round(7.41 * rate)] = 0.0
    chunks = stream_chunks(x, rate)
    assert abs(chunks[0].end / rate - 7.4) < 0.011 and len(chunks) >= 2


def test_recognised_stream_gives_words_and_a_whole_take(synthesizer: Synthesizer, long_speech: DecodedAudio) -> None:
    result, pieces = synthesizer_stream(synthesizer, long_speech, SynthesisRequest(seed=1))
    words = [w.text for w in result.words]
    assert {"hello", "everyone", "question"} <= set(words), words
    assert result.motion.num_frames == math.ceil(long_speech.duration * 30 - 1e-6)
    assert sum(p.motion.num_frames for _, p in pieces) == result.motion.num_frames
    assert np.all(np.isfinite(result.motion.rotations))


def test_silence_streams_a_take_without_words(synthesizer: Synthesizer) -> None:
    silence = DecodedAudio(np.zeros(16000 * 3, np.float32), 16000, "wav", "pcm_s16le", 16000, 1)
    result, pieces = synthesizer_stream(synthesizer, silence, SynthesisRequest())
    assert result.words == [] and result.placements == []
    assert sum(p.motion.num_frames for _, p in pieces) == result.motion.num_frames == 90


def test_wrong_sample_rate_is_refused(synthesizer: Synthesizer) -> None:
    audio = DecodedAudio(np.zeros(8000, np.float32), 8000, "wav", "pcm_s16le", 8000, 1)
    with pytest.raises(SynthesisError, match="16000 Hz"):
        synthesize_streamed(synthesizer, audio, SynthesisRequest(), lambda _: None)


def test_the_shortest_take_is_one_piece(synthesizer: Synthesizer) -> None:
    blip = DecodedAudio(np.zeros(1600, np.float32), 16000, "wav", "pcm_s16le", 16000, 1)  # 0.1 s: 3 frames
    result, pieces = synthesizer_stream(synthesizer, blip, SynthesisRequest())
    assert result.motion.num_frames == 3 and [p.motion.num_frames for _, p in pieces] == [3]
    assert set(result.timings) >= {"transcribe", "retrieve", "generate", "blend", "first_piece", "stream"}
