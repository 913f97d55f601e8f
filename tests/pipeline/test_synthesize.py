"""The whole pipeline on short audio: length to the frame, determinism, documents, calm without speech."""

from __future__ import annotations

import math
import subprocess

import jsonschema
import numpy as np
import pytest

from gesticulate.audio.decode import DecodedAudio, decode_audio
from gesticulate.formats.bvh import parse_bvh
from gesticulate.motion.motion import Motion
from gesticulate.paths import REPO_ROOT
from gesticulate.pipeline import STAGES, SynthesisError, SynthesisRequest, Synthesizer
from gesticulate.pipeline.synthesize import frames_for

RATE = 16000


def wrist_speed(motion: Motion) -> float:
    """Mean speed of both wrists, cm/s."""
    joints = [motion.skeleton.index("LeftHand"), motion.skeleton.index("RightHand")]
    p = motion.positions()[:, joints]
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).mean() * motion.fps)


def test_frames_cover_the_audio_exactly() -> None:
    assert frames_for(RATE, RATE) == 30
    assert frames_for(RATE + 1, RATE) == 31
    assert frames_for(RATE * 64 + RATE // 2, RATE) == 64 * 30 + 15
    assert frames_for(1, RATE) == 1


def test_speech_gives_motion_as_long_as_the_audio(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    stages: list[str] = []
    result = synthesizer.synthesize(speech, SynthesisRequest(style="excited"), lambda s, f: stages.append(s))
    assert result.motion.num_frames == math.ceil(speech.duration * 30 - 1e-6)
    assert np.all(np.isfinite(result.motion.rotations)) and np.all(np.isfinite(result.motion.root_positions))
    assert result.words, "espeak-ng speech should give some recognised words"
    assert [s for s in STAGES[1:] if s in stages] == list(STAGES[1:])
    assert result.gamma is not None and 0.0 <= result.gamma <= 1.0
    # Both documents carry the same motion.
    doc = result.document()
    schema = (REPO_ROOT / "shared" / "motion.schema.json").read_text()
    jsonschema.validate(doc, __import__("json").loads(schema))
    assert len(doc["frames"]) == result.motion.num_frames
    assert doc["gamma"] == pytest.approx(result.gamma)
    assert len(doc["words"]) == len(result.words)
    assert parse_bvh(result.bvh()).num_frames == result.motion.num_frames
    assert result.motion.meta["asr"] == "whisper" and result.motion.meta["language"] == "en"


def test_same_seed_same_motion_other_seed_other_motion(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    text = "Hello everyone, thank you for coming."
    a = synthesizer.synthesize(speech, SynthesisRequest(transcript=text, seed=3))
    b = synthesizer.synthesize(speech, SynthesisRequest(transcript=text, seed=3))
    c = synthesizer.synthesize(speech, SynthesisRequest(transcript=text, seed=4))
    np.testing.assert_array_equal(a.motion.rotations, b.motion.rotations)
    assert np.abs(a.motion.rotations - c.motion.rotations).max() > 1e-2


def test_given_transcript_is_aligned_not_recognised(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    text = "Hello everyone, thank you for coming. Let me count: one, two, three. I am very happy to see you."
    result = synthesizer.synthesize(speech, SynthesisRequest(transcript=text))
    assert [w.text for w in result.words][:4] == ["hello", "everyone", "thank", "you"]
    assert all(0.0 <= w.start <= w.end <= speech.duration + 1e-6 for w in result.words)


def test_other_languages_get_rhythm_gestures_only(synthesizer: Synthesizer) -> None:
    text = "Hallo zusammen, danke, dass ihr gekommen seid. Ich zähle: eins, zwei, drei. Stopp, okay, super."
    wav = subprocess.run(["espeak-ng", "--stdout", "-v", "de", text], capture_output=True, check=True).stdout
    result = synthesizer.synthesize(decode_audio(wav), SynthesisRequest(style="excited"))
    assert result.motion.meta["language"] == "de" and "rhythm gestures only" in str(result.motion.meta["notice"])
    assert result.words and result.placements == []  # heard, shown, but kept from the English retrieval


@pytest.mark.parametrize("kind", ["silence", "noise", "music"])
def test_without_speech_the_motion_is_calm(synthesizer: Synthesizer, speech: DecodedAudio, kind: str) -> None:
    rng = np.random.default_rng(0)
    t = np.arange(RATE * 6) / RATE
    signal = {
        "silence": np.zeros_like(t),
        "noise": 0.1 * rng.standard_normal(len(t)),
        # A chord pulsing twice a second: strong onsets and rhythm, no words.
        "music": 0.1 * sum(np.sin(2 * np.pi * f * t) for f in (220.0, 277.2, 329.6)) * (np.sin(2 * np.pi * 2 * t) > 0),
    }[kind]
    audio = DecodedAudio(signal.astype(np.float32), RATE, "wav", "pcm_f32le", RATE, 1)
    result = synthesizer.synthesize(audio, SynthesisRequest())
    talking = synthesizer.synthesize(speech, SynthesisRequest())
    assert result.motion.num_frames == 6 * 30
    assert np.all(np.isfinite(result.motion.rotations))
    assert wrist_speed(result.motion) < 0.5 * wrist_speed(talking.motion)


def test_user_errors_are_synthesis_errors(synthesizer: Synthesizer, speech: DecodedAudio) -> None:
    with pytest.raises(SynthesisError, match="gamma"):
        synthesizer.synthesize(speech, SynthesisRequest(gamma=3.0))
    with pytest.raises(SynthesisError, match="gamma"):
        synthesizer.synthesize(speech, SynthesisRequest(gamma=float("nan")))


def test_long_or_odd_style_prompts_are_cut_not_refused() -> None:
    req = SynthesisRequest(style="excité 😀 " * 2000 + "\n\t").checked()
    assert len(req.style) <= 200 and "\n" not in req.style


def test_models_loading_in_the_background_fail_where_they_are_first_used(tmp_path) -> None:
    from gesticulate.transcript.engines import AsrConfig

    synth = Synthesizer.load(tmp_path, threads=1, asr=AsrConfig(engine="pocketsphinx"), background=True)
    assert synth.recognizer.engine == "pocketsphinx", "the recogniser is ready at once"
    with pytest.raises(FileNotFoundError, match="minilm"):
        synth.generator  # noqa: B018 - the property waits for the loading thread and raises its error
