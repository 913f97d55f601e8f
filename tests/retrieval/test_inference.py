"""Run-time retrieval on speech it never heard: held-out sentences in the held-out voice (needs models/retrieval, espeak-ng)."""

import itertools
import shutil
import subprocess
import sys
import wave

import numpy as np
import pytest

from gesticulate.retrieval.inference import DEFAULT_DIR

needs_model = pytest.mark.skipif(not (DEFAULT_DIR / "speech_encoder.onnx").is_file(), reason="models/retrieval not exported")
needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng missing")


def test_runtime_retrieval_never_imports_torch() -> None:
    code = "import sys, gesticulate.retrieval.inference as m; m.Retriever; assert 'torch' not in sys.modules, 'torch imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def _speak(text: str, path) -> tuple[np.ndarray, list]:
    import librosa

    from gesticulate.audio.features import audio_features
    from gesticulate.retrieval.data import TEST_VOICE, active_span, spread_words

    cmd = ["espeak-ng", "-v", TEST_VOICE.name, "-p", str(TEST_VOICE.pitch), "-s", "130", "-w", str(path), text]
    subprocess.run(cmd, check=True)
    with wave.open(str(path), "rb") as w:
        y = np.frombuffer(w.readframes(w.getnframes()), np.int16).astype(np.float32) / 32768.0
        y = librosa.resample(y, orig_sr=w.getframerate(), target_sr=16000)
    return y, spread_words(text, active_span(audio_features(y)))


@pytest.fixture(scope="module")
def retriever():
    from gesticulate.retrieval.inference import Retriever

    return Retriever()


@needs_model
@needs_espeak
def test_placements_put_the_one_third_point_on_the_word_one_at_a_time(retriever, tmp_path) -> None:
    from dataclasses import replace

    y, words = _speak("Let me count: one, two, three. Then wave goodbye to everyone here.", tmp_path / "p.wav")
    placements = replace(retriever, margin=-2.0).retrieve(words, y)
    assert placements, "a margin of -2 keeps every window's best unit"
    for p in placements:
        w = words[p.word]
        # The unit's one-third point sits on the matched word's start: the gesture starts before the word.
        assert (p.start <= w.start and abs(p.start + (p.end - p.start) / 3 - w.start) < 1e-6) or p.start == 0.0
    for a, b in itertools.pairwise(placements):
        assert a.end + retriever.min_gap <= b.start + 1e-9  # one unit at a time, with a gap


@needs_model
@needs_espeak
def test_counting_sentence_retrieves_a_counting_unit(retriever, tmp_path) -> None:
    y, words = _speak("Let me count: one, two, three.", tmp_path / "count.wav")
    placements = retriever.retrieve(words, y)
    assert any(p.type.startswith("FINGERS_") for p in placements), placements


@needs_model
def test_keyword_gate_admits_only_units_whose_keywords_are_spoken(retriever) -> None:
    from dataclasses import replace

    from gesticulate.transcript.words import Word

    def said(text: str) -> list:
        return [Word(t, 0.3 * i, 0.3 * i + 0.25) for i, t in enumerate(text.split())]

    thanks = retriever.spoken_units(said("well thank you all"))
    types = {retriever.units[i]["type"] for i in np.flatnonzero(thanks)}
    assert "THANKS" in types and "FINGERS_THREE" not in types
    feats = np.zeros((90, 44), np.float32)
    assert replace(retriever, keyword_gate=True).retrieve_features(said("the of a in"), feats) == []


def test_hands_follow_the_named_side_else_alternate() -> None:
    from gesticulate.retrieval.inference import Placement, choose_hands
    from gesticulate.transcript.words import Word

    units = {"1_SIDE": {"side": "right", "twin": "2_SIDE"}, "2_SIDE": {"side": "left", "twin": "1_SIDE"},
             "3_BIG": {"side": "both", "twin": None}}
    text = ["put", "it", "on", "the", "left", "and", "this", "one", "here"]
    said = [Word(t, i * 0.4, i * 0.4 + 0.3) for i, t in enumerate(text)]
    p = [Placement("1_SIDE", "SIDE", 0.0, 1.0, 3, "the", 1.0), Placement("3_BIG", "BIG", 2.0, 3.0, 5, "and", 1.0),
         Placement("2_SIDE", "SIDE", 4.0, 5.0, 7, "one", 1.0), Placement("2_SIDE", "SIDE", 6.0, 7.0, 8, "here", 1.0)]
    out = choose_hands(p, said, units)
    # "left" is named next to the first: left hand; the two-hand unit stays; then the hands alternate.
    assert [q.unit for q in out] == ["2_SIDE", "3_BIG", "1_SIDE", "2_SIDE"]


def test_run_time_retrieval_imports_nothing_of_training() -> None:
    import subprocess
    import sys

    code = ("import sys, gesticulate.retrieval.inference; "
            "print(sorted(m for m in sys.modules if 'retrieval' in m or m == 'torch'))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert done.stdout.strip() == "['gesticulate.retrieval', 'gesticulate.retrieval.inference']"


@needs_model
def test_words_past_the_analysed_features_are_still_scored(retriever) -> None:
    from gesticulate.transcript.words import Word

    # A live stream can know words before their speech features are analysed: their windows have no audio.
    feats = np.zeros((30, 44), np.float32)
    words = [Word("wave", 2.0, 2.3), Word("goodbye", 2.3, 2.8)]
    frames, seg, f0 = retriever.query(words, feats, words[0].start, words[-1].end)
    assert f0 == 60 and np.all(np.isfinite(frames)) and np.all(np.isfinite(seg))
    assert isinstance(retriever.retrieve_features(words, feats), list)


@needs_model
@needs_espeak
def test_a_window_asked_about_again_comes_from_the_cache(retriever, tmp_path) -> None:
    from dataclasses import replace

    from gesticulate.audio.features import audio_features

    y, words = _speak("Let me count: one, two, three. Then wave goodbye to everyone here.", tmp_path / "c.wav")
    feats = audio_features(y)
    loose = replace(retriever, margin=-2.0)  # every window's best unit is a candidate
    fresh = loose.candidates(words, feats)
    cache: dict = {}
    assert loose.candidates(words[:6], feats, cache)  # a stream asks about the first words first
    encoded: list[int] = []
    speech = loose.speech
    counting = replace(loose)
    counting.speech = type("Counting", (), {"encode": lambda self, *a: encoded.append(1) or speech.encode(*a)})()
    again = counting.candidates(words, feats, cache)
    assert again == fresh, "the cache changes nothing"
    windows = sum(max(1, len(words) - n + 1) for n in (3, 5, 7))
    assert 0 < len(encoded) < windows, "the windows of the first words are not encoded again"
    assert counting.candidates(words, feats[:60], cache) != [] and len(cache) > windows, "fewer features: asked anew"


@needs_model
@needs_espeak
def test_a_negated_word_places_nothing_unless_the_type_shows_the_negation(retriever, tmp_path) -> None:
    from dataclasses import replace

    loose = replace(retriever, margin=-2.0)  # every window's best unit is a candidate
    y, words = _speak("I think I will go shopping if I am not that tired.", tmp_path / "tired.wav")
    tired = [i for i, w in enumerate(words) if w.text.strip(".,").lower() == "tired"]
    kept = loose.candidates(words, _features(y))
    assert kept and all(p.word not in tired or p.type in retriever._negating for p in kept)
    y, words = _speak("I think I will go shopping because I am so tired.", tmp_path / "so.wav")
    tired = [i for i, w in enumerate(words) if w.text.strip(".,").lower() == "tired"]
    assert any(p.word in tired for p in loose.candidates(words, _features(y)))
    assert {"NO", "NOT_ME", "DONT_LIKE"} <= retriever._negating


@needs_model
@needs_espeak
def test_a_unit_is_anchored_on_a_content_word_where_its_window_has_one(retriever, tmp_path) -> None:
    from dataclasses import replace

    from gesticulate.text.english import is_function_word
    from gesticulate.transcript.words import normalize_word

    loose = replace(retriever, margin=-2.0)
    # Every window of three words or more holds a content word here.
    y, words = _speak("Monday mornings the whole team feels tired, then lunch arrives and spirits lift.", tmp_path / "w.wav")
    found = loose.candidates(words, _features(y))
    assert found
    for p in found:
        said = normalize_word(words[p.word].text)
        keyword = retriever.keywords.word_matches(said, retriever.type_index[p.type])
        assert keyword or not is_function_word(said), (said, p.type)
    y, words = _speak("After you.", tmp_path / "after.wav")  # function words only: an idiom still gets its gesture
    assert loose.candidates(words, _features(y))


def _features(y: np.ndarray) -> np.ndarray:
    from gesticulate.audio.features import audio_features

    return audio_features(y)
