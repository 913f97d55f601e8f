from __future__ import annotations

from pathlib import Path

import pytest

from gesticulate.transcript.asr_model import AsrModelError
from gesticulate.transcript.engines import AsrConfig, load_recognizer
from gesticulate.transcript.recognize import PocketsphinxRecognizer
from gesticulate.transcript.whisper import WhisperRecognizer
from tests.transcript.speech import RATE, Speech, inside


def test_flags_over_environment_over_defaults(tmp_path: Path) -> None:
    assert AsrConfig.from_env(env={}).engine == "whisper"
    assert AsrConfig.from_env(env={}).whisper.model_dir is None  # the assembled base model
    env = {"GESTICULATE_ASR": "pocketsphinx", "GESTICULATE_ASR_MODEL": str(tmp_path)}
    assert AsrConfig.from_env(env=env).engine == "pocketsphinx"
    assert AsrConfig.from_env(env=env).whisper.model_dir == tmp_path
    flagged = AsrConfig.from_env(engine="Whisper", model_dir=tmp_path / "other", threads=1, env=env)
    assert flagged.engine == "whisper" and flagged.whisper.model_dir == tmp_path / "other"
    assert flagged.whisper.threads == 1 and flagged.pocketsphinx.workers == 1
    with pytest.raises(ValueError, match="unknown speech recogniser 'vosk': choose one of whisper, pocketsphinx"):
        AsrConfig.from_env(engine="vosk", env={})


def test_the_engine_switch(speech: Speech, whisper: WhisperRecognizer, tmp_path: Path) -> None:
    sphinx = load_recognizer(AsrConfig.from_env(engine="pocketsphinx", env={}))
    assert isinstance(sphinx, PocketsphinxRecognizer)
    heard = sphinx.transcribe(speech.samples, RATE)
    assert heard.engine == "pocketsphinx" and heard.language == "en" and heard.language_probability is None
    assert heard.words and all(w.text == w.text.lower() for w in heard.words)
    # Another faster-whisper folder through the environment: here the base model's files, linked.
    folder = tmp_path / "my-model"
    folder.mkdir()
    for f in whisper.model_dir.iterdir():
        (folder / f.name).symlink_to(f)
    other = load_recognizer(AsrConfig.from_env(env={"GESTICULATE_ASR_MODEL": str(folder)}))
    assert isinstance(other, WhisperRecognizer) and other.model_dir == folder
    assert other.recognize(speech.samples, RATE) == whisper.recognize(speech.samples, RATE)


def test_a_missing_model_names_the_fallback(tmp_path: Path) -> None:
    config = AsrConfig.from_env(env={"GESTICULATE_ASR_MODEL": str(tmp_path / "gone")})
    with pytest.raises(AsrModelError, match="--asr pocketsphinx"):
        load_recognizer(config)


def test_a_chunk_of_a_stream_is_in_the_stream_clock(speech: Speech) -> None:
    sphinx = PocketsphinxRecognizer()
    shifted = sphinx.recognize_chunk(speech.samples, RATE, 12.5)
    assert len(shifted) >= 5
    assert all(inside(w, [(a + 12.5, b + 12.5) for a, b in speech.spans], slack=0.3) for w in shifted)
