from pathlib import Path

import pytest

from gesticulate.library.texts import (
    MIN_SENTENCES,
    LibraryTexts,
    TypeText,
    forms,
    load_texts,
    mentions,
    parse_types,
    problems,
    swap_sides,
)


def test_swap_sides():
    assert swap_sides("WAVE_LEFT_HAND") == "WAVE_RIGHT_HAND"
    assert swap_sides("RAISE_RIGHT_HAND") == "RAISE_LEFT_HAND"
    assert swap_sides("Raise your left hand, not the Right one.") == "Raise your right hand, not the Left one."
    assert swap_sides("leftover rights") == "leftover rights"


def test_keywords_match_whole_stemmed_words_and_phrases():
    assert {"waves", "waved", "waving"} <= forms("wave") and {"stopped", "stopping"} <= forms("stop")
    assert mentions("She waved at us.", "wave") and mentions("Don't stop, they're stopping!", "stop")
    assert not mentions("Here is her bag.", "here's")
    assert not any(mentions(s, k) for s, k in (("His coat.", "hi"), ("I used it.", "us"), ("Noted.", "not"), ("Seed.", "see")))
    assert mentions("Hand it over, then.", "hand over") is False
    assert mentions("Please hand over the keys.", "hand over")
    assert not mentions("Everyone is here.", "one")
    assert not mentions("The youth club.", "you")


def _write(tmp: Path, types: str, sentences: dict[str, list[str]], neutral: list[str]) -> Path:
    (tmp / "types.txt").write_text(types)
    (tmp / "sentences").mkdir()
    for name, lines in sentences.items():
        (tmp / "sentences" / f"{name}.txt").write_text("# a comment\n" + "\n".join(lines) + "\n\n")
    (tmp / "neutral.txt").write_text("\n".join(neutral))
    return tmp


def test_types_file_merges_source_types_and_reads_sentences(tmp_path):
    d = _write(tmp_path, "# header\nHELLO | waves a hand: hi [WAVE_LEFT_HAND, WAVE_RIGHT_HAND] | hello, hi\n"
               "BIG | arms wide | big, huge\n", {"HELLO": ["Hello there.", "Good to see you."]}, ["It rained."])
    texts = load_texts(d)
    assert set(texts.types) == {"HELLO", "BIG"}
    hello = texts.types["HELLO"]
    assert hello.description == "Waves a hand: hi." and hello.keywords == ("hello", "hi")
    assert hello.sentences == ("Hello there.", "Good to see you.")
    assert texts.meaning_of("WAVE_RIGHT_HAND") == "HELLO" and texts.meaning_of("BIG") == "BIG"
    with pytest.raises(KeyError, match="WAVE_BOTH"):
        texts.meaning_of("WAVE_BOTH")
    assert hello.is_paraphrase("Good to see you.") and not hello.is_paraphrase("Hi!")


def test_malformed_types_file_says_where(tmp_path):
    (tmp_path / "types.txt").write_text("HELLO | no keywords here\n")
    with pytest.raises(ValueError, match="entry 1"):
        parse_types(tmp_path / "types.txt")


def test_problems_name_each_broken_rule(tmp_path):
    few = [f"Big thing number {i}." for i in range(5)]
    d = _write(tmp_path, "BIG | arms wide | big\nSMALL | hands close | small\n", {"BIG": [*few, few[0]], "TINY": ["x"]},
               ["A sentence.", "Big thing number 1.", "A sentence."])
    found = "\n".join(problems(load_texts(d), d))
    assert "TINY.txt names no type" in found
    assert "SMALL: no sentences/SMALL.txt" in found
    assert f"BIG: 5 distinct sentences, at least {MIN_SENTENCES}" in found
    assert "BIG: 0% of sentences avoid every keyword" in found
    assert "neutral.txt: 2 distinct" in found and "neutral.txt: also a BIG sentence" in found
    assert "BIG: sentence repeated in sentences/BIG.txt: 'Big thing number 0.'" in found
    assert "neutral.txt: sentence repeated: 'A sentence.'" in found


def test_sentences_for_rotates_over_the_pool():
    t = TypeText("X", "x.", ("x",), (), tuple(f"s{i}" for i in range(40)))
    texts = LibraryTexts({"X": t})
    a, b = texts.sentences_for("X", 0), texts.sentences_for("X", 1)
    assert len(set(a)) == 4 and a != b and set(a) <= set(t.sentences)
    long = TypeText("Y", "y.", ("y",), (), ("One two three four five six seven eight nine ten.", "Short one.", "Two words.",
                                            "Three words here.", "Four words right here."))
    short = LibraryTexts({"Y": long}).sentences_for("Y", 0, seconds=1.0)
    assert len(short) == 4 and all(len(s.split()) <= 7 for s in short)


def test_the_committed_texts_keep_their_rules():
    texts = load_texts()
    assert len(texts.types) >= 120
    assert all(t.keywords and t.description.endswith((".", "?")) for t in texts.types.values()), [
        t.name for t in texts.types.values() if not t.keywords]
    assert problems(texts) == []
