from __future__ import annotations

from gesticulate.transcript.recognizer import NOT_ENGLISH_NOTICE, Transcription
from gesticulate.transcript.words import Word


def test_english_and_other_languages() -> None:
    words = [Word("hallo", 0.1, 0.4)]
    german = Transcription(words, "de", 0.91, "whisper")
    assert not german.is_english and german.english_words() == []
    assert german.metadata() == {"asr": "whisper", "language": "de", "language_probability": 0.91,
                                 "notice": NOT_ENGLISH_NOTICE}
    english = Transcription([Word("hello", 0.1, 0.4)], "en", 0.98765, "whisper")
    assert english.is_english and english.english_words() == english.words
    assert english.metadata() == {"asr": "whisper", "language": "en", "language_probability": 0.988}
    nothing = Transcription([], None, None, "pocketsphinx")  # no speech: nothing to warn about
    assert nothing.is_english and nothing.metadata() == {"asr": "pocketsphinx", "language": None}
