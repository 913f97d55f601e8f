"""Praat TextGrid reader: the long ("ooTextFile" with labels) and the short format, UTF-8 or UTF-16."""

from __future__ import annotations

import re
from pathlib import Path

from gesticulate.transcript.words import Word

# Values only: quoted strings (a quote inside is doubled), numbers, <exists>/<absent> flags.
# Labels ("xmin =", "intervals [3]:") are skipped, which makes one parser read both formats.
_TOKEN = re.compile(r'"((?:[^"]|"")*)"|\[[^\]]*\]|(<exists>|<absent>)|([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)')


class TextGridError(ValueError):
    """The file is not a TextGrid this reader understands."""


def read_textgrid_tiers(source: Path | str | bytes) -> dict[str, list[Word]]:
    """Every tier by name: interval tiers as their non-empty intervals, point tiers as zero-length words."""
    text = _text_of(source)
    tokens: list[str | float] = []
    for m in _TOKEN.finditer(text):
        if m.group(1) is not None:
            tokens.append(m.group(1).replace('""', '"'))
        elif m.group(2) is not None:
            tokens.append(m.group(2))
        elif m.group(3) is not None:
            tokens.append(float(m.group(3)))
    try:
        return _parse(tokens)
    except (IndexError, TypeError, ValueError) as e:
        raise TextGridError(f"not a readable TextGrid ({e})") from e


def read_textgrid(source: Path | str | bytes, tier: str = "words") -> list[Word]:
    tiers = read_textgrid_tiers(source)
    if tier not in tiers:
        raise TextGridError(f"no tier {tier!r} (tiers: {', '.join(tiers) or 'none'})")
    return tiers[tier]


def _text_of(source: Path | str | bytes) -> str:
    if isinstance(source, Path):
        source = source.read_bytes()
    if isinstance(source, str):
        return source
    if source.startswith((b"\xff\xfe", b"\xfe\xff")):
        return source.decode("utf-16")
    return source.decode("utf-8-sig", errors="replace")


def _parse(tokens: list[str | float]) -> dict[str, list[Word]]:
    # Header: "ooTextFile", "TextGrid", xmin, xmax, <exists>, tier count.
    if len(tokens) < 4 or tokens[0] != "ooTextFile" or tokens[1] != "TextGrid":
        raise TextGridError("missing the 'ooTextFile' / 'TextGrid' header")
    pos = 4
    if tokens[pos] == "<absent>":
        return {}
    if tokens[pos] != "<exists>":
        raise TextGridError("expected the 'tiers? <exists>' flag")
    n_tiers = int(_num(tokens[pos + 1]))
    pos += 2
    tiers: dict[str, list[Word]] = {}
    for _ in range(n_tiers):
        kind, name = str(tokens[pos]), str(tokens[pos + 1])
        count = int(_num(tokens[pos + 4]))
        pos += 5
        words: list[Word] = []
        if kind == "IntervalTier":
            for _ in range(count):
                start, end, label = _num(tokens[pos]), _num(tokens[pos + 1]), str(tokens[pos + 2])
                pos += 3
                if label.strip():
                    words.append(Word(label.strip(), start, end))
        elif kind == "TextTier":
            for _ in range(count):
                time, label = _num(tokens[pos]), str(tokens[pos + 1])
                pos += 2
                words.append(Word(label.strip(), time, time))
        else:
            raise TextGridError(f"unknown tier class {kind!r}")
        tiers[name] = words
    return tiers


def _num(token: str | float) -> float:
    if isinstance(token, str):
        raise TextGridError(f"expected a number, found {token!r}")
    return token
