from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from gesticulate.transcript.textgrid import TextGridError, read_textgrid, read_textgrid_tiers
from gesticulate.transcript.words import Word

LONG = '''File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2.5
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "words"
        xmin = 0
        xmax = 2.5
        intervals: size = 4
        intervals [1]:
            xmin = 0
            xmax = 0.42
            text = ""
        intervals [2]:
            xmin = 0.42
            xmax = 0.9
            text = "Hello,"
        intervals [3]:
            xmin = 0.9
            xmax = 1.7
            text = "say ""hi"" 3 times"
        intervals [4]:
            xmin = 1.7
            xmax = 2.5
            text = " "
    item [2]:
        class = "TextTier"
        name = "beats"
        xmin = 0
        xmax = 2.5
        points: size = 2
        points [1]:
            number = 0.5
            mark = "b1"
        points [2]:
            number = 1.25e0
            mark = "b2"
'''

# The same grid in Praat's short text format: values only, one per line.
SHORT = '''File type = "ooTextFile"
Object class = "TextGrid"

0
2.5
<exists>
2
"IntervalTier"
"words"
0
2.5
4
0
0.42
""
0.42
0.9
"Hello,"
0.9
1.7
"say ""hi"" 3 times"
1.7
2.5
" "
"TextTier"
"beats"
0
2.5
2
0.5
"b1"
1.25
"b2"
'''

EXPECTED = {
    "words": [Word("Hello,", 0.42, 0.9), Word('say "hi" 3 times', 0.9, 1.7)],
    "beats": [Word("b1", 0.5, 0.5), Word("b2", 1.25, 1.25)],
}


@pytest.mark.parametrize("text", [LONG, SHORT], ids=["long", "short"])
def test_both_formats(text: str) -> None:
    assert read_textgrid_tiers(text) == EXPECTED


def test_utf16_file_with_bom(tmp_path: Path) -> None:
    path = tmp_path / "grid.TextGrid"
    path.write_bytes(LONG.replace("Hello,", "Grüße,").encode("utf-16"))
    assert read_textgrid(path)[0] == Word("Grüße,", 0.42, 0.9)


def test_missing_tier_and_not_a_textgrid() -> None:
    with pytest.raises(TextGridError, match="no tier 'phones'"):
        read_textgrid(LONG, tier="phones")
    with pytest.raises(TextGridError, match="header"):
        read_textgrid_tiers("just some text 1 2 3")
    with pytest.raises(TextGridError):
        read_textgrid_tiers(LONG[: LONG.index("intervals [3]")])  # cut off mid-tier


def test_the_beat2_textgrid(data_root: Path) -> None:
    path = data_root / "beat2" / "2_scott_0_1_1.TextGrid"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    tiers = read_textgrid_tiers(path)
    assert set(tiers) >= {"words", "phones"}
    words = tiers["words"]
    assert words[0] == Word("the", 1.42, 1.52) and words[1].text == "first"
    assert all(a.end <= b.start for a, b in itertools.pairwise(words))
    assert 150 < len(words) < 220 and words[-1].end <= 64.1
