from __future__ import annotations

import itertools
import shutil
from pathlib import Path

import numpy as np
import pytest

from gesticulate.audio.decode import decode_audio
from gesticulate.transcript.asr_model import AsrModelError
from gesticulate.transcript.evaluate import score_words
from gesticulate.transcript.textgrid import read_textgrid
from gesticulate.transcript.whisper import (
    WINDOW_FRAMES,
    WhisperConfig,
    WhisperRecognizer,
    _EncoderReuse,
    _ShortEncoder,
    is_stock_phrase,
    split_word,
    tidy,
    trim_to_speech,
    unpadded_frames,
)
from gesticulate.transcript.words import Word
from tests.transcript.speech import RATE, Speech, babble, band, inside, lay_out, organ, say_in

needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng (Debian package) makes the speech")


def truth(speech: Speech) -> list[Word]:
    return [Word(t, a, b) for phrase, (a, b) in zip(speech.phrases, speech.spans, strict=True) for t in phrase.split()]


def test_hears_the_words_at_their_times(whisper: WhisperRecognizer, speech: Speech) -> None:
    heard = whisper.transcribe(speech.samples, RATE)
    assert heard.language == "en" and heard.language_probability is not None and heard.language_probability > 0.5
    assert score_words(truth(speech), heard.words).wer <= 0.2  # pocketsphinx: < 0.9 is all it manages here
    assert all(w.text == w.text.lower() and w.text.strip(".,!?") == w.text for w in heard.words)
    duration = len(speech.samples) / RATE
    assert all(0 <= w.start <= w.end <= duration for w in heard.words)
    assert all(a.end <= b.start for a, b in itertools.pairwise(heard.words))
    assert all(inside(w, speech.spans, slack=0.5) for w in heard.words)


def test_resampled_input_keeps_the_clock(whisper: WhisperRecognizer, speech: Speech) -> None:
    x48 = np.repeat(speech.samples, 3)  # 48 kHz, crudely: the times must come back in seconds
    words = whisper.recognize(x48, 48000)
    assert len(words) >= 10 and all(inside(w, speech.spans, slack=0.5) for w in words)


@pytest.mark.parametrize("name", ["silence", "hiss", "white noise", "organ", "band"])
def test_no_words_out_of_ten_seconds_without_speech(whisper: WhisperRecognizer, name: str) -> None:
    rng = np.random.default_rng(0)
    n = 10 * RATE
    makers = {
        "silence": lambda: np.zeros(n, np.float32),
        "hiss": lambda: rng.normal(0, 1e-3, n).astype(np.float32),
        "white noise": lambda: rng.normal(0, 0.1, n).astype(np.float32),
        "organ": lambda: organ(10),  # these two pass the VAD: Whisper itself must find nothing
        "band": lambda: band(10),
    }
    signal = makers[name]()
    heard = whisper.transcribe(signal, RATE)
    assert heard.words == []


@needs_espeak
def test_almost_no_words_out_of_a_minute_of_babble(whisper: WhisperRecognizer) -> None:
    # Eight talkers at once: the VAD rightly hears speech, and greedy Whisper loops on "I'm going to be a little
    # bit more careful." 126 times; the compression-ratio and log-probability checks must drop it.
    heard = whisper.transcribe(babble(60), RATE)
    assert len(heard.words) <= 3


def test_a_word_reaching_over_a_pause_gives_the_stretch_before_it_to_its_neighbour() -> None:
    mask = np.zeros(100, bool)
    mask[10:40] = mask[60:80] = True  # speech 0.1-0.4 s and 0.6-0.8 s, 10 ms frames
    words = [Word("today", 0.1, 0.3), Word("i", 0.3, 0.65), Word("would", 0.65, 0.8), Word("ah", 0.85, 0.95)]
    trimmed = trim_to_speech(words, mask, 0.01)
    assert [t for w in trimmed for t in (w.start, w.end)] == pytest.approx([0.1, 0.3, 0.6, 0.65, 0.65, 0.8, 0.85, 0.95])
    early_end = trim_to_speech([Word("today", 0.1, 0.62), Word("i", 0.62, 0.7)], mask, 0.01)
    assert (early_end[0].end, early_end[1].start) == pytest.approx((0.4, 0.62))  # the pause after it given up too


def test_stock_phrases_are_whole_windows_of_what_whisper_says_over_noise() -> None:
    assert is_stock_phrase(" Thank you very much.") and is_stock_phrase("Thank you. Thank you. Thanks!")
    assert not is_stock_phrase(" Thank you for coming.") and not is_stock_phrase("") and not is_stock_phrase(" ...")


@needs_espeak
def test_a_spoken_thank_you_is_kept(whisper: WhisperRecognizer) -> None:
    # The stock-phrase checks must leave a clearly spoken one alone, even when it is all that is said.
    for said in ("Thank you very much.", "Thank you."):  # the short one is decoded at a log-probability of -0.74
        heard = whisper.transcribe(lay_out([said], [1.0]).samples, RATE)
        assert " ".join(w.text for w in heard.words) == said.lower().rstrip(".")


@needs_espeak
def test_other_languages_are_detected_and_kept_from_the_english_models(whisper: WhisperRecognizer) -> None:
    german = say_in("Guten Morgen. Ich möchte heute mit dir über das Wetter sprechen, es ist sehr kalt draußen.", "de")
    heard = whisper.transcribe(german, RATE)
    assert heard.language == "de" and not heard.is_english
    assert heard.words and heard.english_words() == []
    assert "rhythm gestures only" in str(heard.metadata()["notice"])
    assert whisper.configured(language="en").transcribe(german, RATE).language == "en"  # a language given is kept
    with pytest.raises(ValueError, match="fixed when the model loads"):
        whisper.configured(threads=2)


def test_a_chunk_is_heard_with_what_came_before(whisper: WhisperRecognizer, speech: Speech) -> None:
    cut = round((speech.spans[1][1] + speech.spans[2][0]) / 2 * RATE)  # in the pause before the last phrase
    first = whisper.recognize_chunk(speech.samples[:cut], RATE, 0.0)
    second = whisper.recognize_chunk(speech.samples[cut:], RATE, cut / RATE, known=first)
    assert [w.text for w in second] == ["please", "open", "the", "door"]
    assert all(inside(w, speech.spans[2:], slack=0.5) for w in second)


def test_the_language_detection_reuses_the_first_window(whisper: WhisperRecognizer, speech: Speech) -> None:
    calls: list[tuple[int, ...]] = []
    reuse = whisper._reuse
    inner = reuse._encode
    reuse._encode = lambda f: calls.append(f.shape) or inner(f)
    try:
        whisper.transcribe(speech.samples, RATE)  # one window: detection and decoding share one encoder pass
    finally:
        reuse._encode = inner
    assert len(calls) == 1


def test_the_encoder_reads_the_speech_and_a_tail_not_the_whole_padded_window(
    whisper: WhisperRecognizer, speech: Speech
) -> None:
    seen: list[int] = []
    short = whisper._reuse._encode
    inner = short._encode
    short._encode = lambda f: seen.append(f.shape[-1]) or inner(f)
    try:
        heard = whisper.transcribe(speech.samples, RATE)
    finally:
        short._encode = inner
    frames = len(speech.samples) / RATE * 100
    assert len(seen) == 1 and seen[0] < WINDOW_FRAMES and seen[0] <= frames + whisper.config.encoder_tail_frames + 2
    assert score_words(truth(speech), heard.words).wer <= 0.2


@needs_espeak
def test_only_english_is_judged_on_the_short_encoding(whisper: WhisperRecognizer, speech: Speech) -> None:
    whole: list[int] = []
    inner = whisper._whole_encode
    whisper._whole_encode = lambda f: whole.append(f.shape[-1]) or inner(f)
    try:
        english = whisper.transcribe(speech.samples, RATE)
        assert english.language == "en" and whole == []
        german = whisper.transcribe(say_in("Wir fahren morgen mit dem Zug nach Berlin.", "de"), RATE)
    finally:
        whisper._whole_encode = inner
    assert german.language == "de" and whole == [WINDOW_FRAMES]  # read whole, then decoded from that encoding


def test_a_window_is_cut_after_its_speech() -> None:
    window = np.zeros((1, 80, WINDOW_FRAMES), np.float32)
    assert unpadded_frames(window) == 0
    window[0, 3, :401] = -0.7  # one bin is enough: padding is zero in all of them
    assert unpadded_frames(window) == 401
    lengths: list[int] = []
    short = _ShortEncoder(lambda f: lengths.append(f.shape[-1]), tail_frames=300, min_frames=1000)
    short(window)
    window[0, :, :2500] = -0.7
    short(window)
    window[:] = -0.7
    short(window)
    assert lengths == [1000, 2800, WINDOW_FRAMES]  # at least the minimum, never past the window
    window[0, 0, :901] = 0.1
    window[0, :, 901:] = 0.0
    short(window)
    assert lengths[-1] == 1202  # an even length: the encoder halves the frames


def test_encoder_reuse_matches_by_content() -> None:
    calls: list[int] = []
    reuse = _EncoderReuse(lambda f: calls.append(1) or float(f.sum()))
    a = np.ones((2, 3), np.float32)
    assert reuse.prime(a) == 6.0 and len(calls) == 1
    assert reuse(a.copy()) == 6.0 and len(calls) == 1  # handed back
    assert reuse(a.copy()) == 6.0 and len(calls) == 2  # once only
    reuse.prime(a)
    assert reuse(a * 2) == 12.0 and len(calls) == 4


def test_words_are_split_and_tidied() -> None:
    assert split_word(" Hello,", 1.0, 2.0) == [Word("hello", 1.0, 2.0)]
    assert split_word(" ...", 1.0, 2.0) == []
    a, b = split_word(" well-known", 1.0, 3.0)
    assert (a.text, b.text) == ("well", "known") and a.start == 1.0 and a.end == b.start and b.end == 3.0
    words = tidy([Word("b", 1.0, 1.5), Word("a", -0.2, 1.2), Word("c", 1.4, 9.0)], duration=5.0)
    assert [w.text for w in words] == ["a", "b", "c"]
    assert words[0].start == 0.0 and words[1].start == 1.2 and words[2].start == 1.5 and words[2].end == 5.0


def test_missing_or_damaged_user_folder(tmp_path: Path) -> None:
    with pytest.raises(AsrModelError, match=r"no Whisper model folder.*pocketsphinx"):
        WhisperRecognizer(WhisperConfig(model_dir=tmp_path / "nowhere"))
    folder = tmp_path / "broken"
    folder.mkdir()
    for name in ("config.json", "tokenizer.json", "vocabulary.txt"):
        (folder / name).write_text("{}")
    (folder / "model.bin").write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(AsrModelError, match=r"cannot load the Whisper model.*pocketsphinx"):
        WhisperRecognizer(WhisperConfig(model_dir=folder))


def test_real_speech_excerpt(whisper: WhisperRecognizer, data_root: Path) -> None:
    wav, grid = data_root / "beat2" / "2_scott_0_1_1.wav", data_root / "beat2" / "2_scott_0_1_1.TextGrid"
    if not wav.is_file():
        pytest.skip(f"{wav} not found")
    start, end = 1.2, 21.3
    audio = decode_audio(wav)
    heard = whisper.recognize(audio.samples[round(start * RATE) : round(end * RATE)], RATE)
    ref = [w for w in read_textgrid(grid) if start <= w.start and w.end <= end]
    scores = score_words(ref, [Word(w.text, w.start + start, w.end + start) for w in heard])
    assert scores.wer < 0.15  # pocketsphinx: about 0.5 (docs/ASR.md)
    assert np.median(scores.start_errors()) < 0.12
