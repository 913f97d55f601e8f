from gesticulate.text.english import is_function_word, negated


def said(text: str) -> list[str]:
    return text.split()


def test_a_negator_reaches_three_words_on() -> None:
    words = said("if i'm not that very tired today")
    assert negated(words, words.index("tired")) and not negated(words, words.index("not"))
    assert not negated(said("i am so tired"), 3)
    assert not negated(said("no no no i am really tired"), 6)  # four words on: out of reach


def test_articles_and_pronouns_carry_no_meaning_to_show() -> None:
    assert all(is_function_word(w) for w in ("the", "a", "of", "me", "i", "are"))
    assert not any(is_function_word(w) for w in ("tired", "week", "helpful", "three", "goodbye"))
