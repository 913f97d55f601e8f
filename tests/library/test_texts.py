from gesticulate.library.texts import TEXTS, sentences_for, swap_sides


def test_swap_sides():
    assert swap_sides("WAVE_LEFT_HAND") == "WAVE_RIGHT_HAND"
    assert swap_sides("RAISE_RIGHT_HAND") == "RAISE_LEFT_HAND"
    assert swap_sides("Raise your left hand, not the Right one.") == "Raise your right hand, not the Left one."
    assert swap_sides("leftover rights") == "leftover rights"


def test_every_type_has_five_distinct_sentences_and_variants_rotate():
    for kind, text in TEXTS.items():
        assert len(set(text.sentences)) >= 5, kind
        assert text.keywords and text.description.endswith((".", "!", "?")), kind
    assert sentences_for("BOW", 0) != sentences_for("BOW", 1)
    assert len(set(sentences_for("BOW", 3))) == 4
