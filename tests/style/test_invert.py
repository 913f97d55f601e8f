from pathlib import Path

import pytest

from gesticulate.style.wordnet import DEFAULT_ROOT, WordNet

if not (DEFAULT_ROOT / "index.adj").is_file():
    pytest.skip("Debian's wordnet-base is not installed", allow_module_level=True)

from gesticulate.style.invert import invert_prompt


@pytest.mark.parametrize(
    ("prompt", "inverted"),
    [
        ("relaxed", "tense"),
        ("not happy", "happy"),
        ("unhappy", "happy"),
        ("tired and sad", "rested and glad"),
        ("like a confident teacher", "like a diffident teacher"),
        ("energetic", "lethargic"),
        ("old", "young"),
        ("feminine", "masculine"),
        ("isn't confident", "is confident"),
        ("not-confident", "confident"),
        ("I am not tired, but angry", "I am tired, but unangry"),
        ("giant", "little"),
        ("like a robot", "not like a robot"),
        ("speak slowly", "speak quickly"),
    ],
)
def test_inversion(prompt: str, inverted: str) -> None:
    assert invert_prompt(prompt) == inverted


def test_reader_finds_antonyms_directly_and_through_heads() -> None:
    wn = WordNet(Path(DEFAULT_ROOT))
    assert wn.antonyms("relaxed", "a")[0] == "tense"
    assert "glad" in wn.antonyms("sad", "a")
    assert wn.antonyms("quickly", "r")[0] == "slowly"
    assert wn.lemma("happier", "a") == "happy"
    assert wn.antonyms("teacher", "a") == []


def test_missing_database_is_reported(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        WordNet(tmp_path)
