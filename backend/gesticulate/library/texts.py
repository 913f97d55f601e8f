"""The library's language, read from data files (one per source) and validated.

``data/types.txt``            ``TYPE | meaning [merged source types] | keywords``: one line per type.
``data/sentences/TYPE.txt``   sentences written for the type, one a line.
``data/neutral.txt``          sentences that deserve no semantic gesture.
``data/beat2_labels.json``    the BEAT2 take's transcript cut into sentences, each word that deserves
                              a gesture labelled with its type.

Types are by meaning: the sources' own names (``WAVE_LEFT_HAND``, ``THUMBS_UP``, ...) are
listed in brackets after the type they merge into, so mirror images and same-meaning
gestures of different sources share one type and one set of sentences. Texts live in data
files so that writers can extend them without touching code; :func:`problems` checks the
rules the retriever's training relies on (enough sentences per type, enough paraphrase).
"""

from __future__ import annotations

import json
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

DATA_DIR = Path(__file__).parent / "data"
MIN_SENTENCES = 30
MIN_PARAPHRASE_SHARE = 1.0 / 3.0
MIN_NEUTRAL = 500
PER_UNIT = 4  # sentences stored (and spoken) with each unit in the library
# espeak-ng's fastest rate (450 wpm) speaks about 7 words a second: a unit gets no sentence longer than that.
MAX_WORDS_PER_S = 7.0

_WORD = re.compile(r"[a-z0-9]+(?:'[a-z]+)?")
_MERGED = re.compile(r"\s*\[([A-Z0-9_, ]+)\]\s*")


def forms(word: str) -> frozenset[str]:
    """A word and its regular inflections ("wave": waves, waved, waving; "stop": stopped, stopping).

    Short words get few forms, so that "hi" does not match "his", "us" "used" or "not" "noted".
    """
    w = word.lower()
    out = {w, w + "'s"}
    if w.endswith(("s", "x", "z", "ch", "sh", "o")):
        out.add(w + "es")
    if len(w) >= 3:
        out.add(w + "s")
    if len(w) >= 4:
        out |= {w[:-1] + "ing", w + "d"} if w.endswith("e") else {w + "ing", w + "ed"}
    if w.endswith("y") and len(w) >= 4:
        out |= {w[:-1] + "ies", w[:-1] + "ied"}
    if len(w) >= 3 and w[-1] not in "aeiouwxy" and w[-2] in "aeiou" and w[-3] not in "aeiou":
        out |= {w + w[-1] + "ed", w + w[-1] + "ing"}
    return frozenset(out)


def words(text: str) -> list[str]:
    return _WORD.findall(text.lower().replace("\u2019", "'"))


def mentions(sentence: str, keyword: str) -> bool:
    """Whether the keyword, a word or a phrase, occurs in the sentence as whole words (any regular inflection)."""
    ws, kw = words(sentence), [forms(k) for k in words(keyword)]
    return bool(kw) and any(all(ws[i + j] in f for j, f in enumerate(kw)) for i in range(len(ws) - len(kw) + 1))


@dataclass(frozen=True)
class TypeText:
    name: str
    description: str
    keywords: tuple[str, ...]
    merged: tuple[str, ...] = ()  # source type names that mean this type
    sentences: tuple[str, ...] = ()

    def is_paraphrase(self, sentence: str) -> bool:
        return not any(mentions(sentence, k) for k in self.keywords)


@dataclass(frozen=True)
class Beat2Label:
    word: int  # index into the non-empty intervals of the TextGrid's "words" tier
    text: str
    type: str


@dataclass(frozen=True)
class Beat2Sentence:
    start: float
    end: float
    first_word: int
    last_word: int
    text: str
    labels: tuple[Beat2Label, ...]


@dataclass(frozen=True)
class LibraryTexts:
    types: dict[str, TypeText]
    neutral: tuple[str, ...] = ()
    beat2: tuple[Beat2Sentence, ...] = ()
    aliases: dict[str, str] = field(default_factory=dict)  # source type -> type

    def meaning_of(self, source_type: str) -> str:
        """The type a source's own type name belongs to (itself if it is a type)."""
        if source_type in self.types:
            return source_type
        if source_type in self.aliases:
            return self.aliases[source_type]
        raise KeyError(f"source type {source_type} is neither a type in types.txt nor merged into one")

    def sentences_for(self, kind: str, variant: int, count: int = PER_UNIT, seconds: float | None = None) -> tuple[str, ...]:
        """``count`` sentences of the type; variants start at different offsets so they say different things.
        With ``seconds``, only sentences that can be spoken in that time (``MAX_WORDS_PER_S``) where there are enough."""
        pool = self.types[kind].sentences
        if seconds is not None:
            fit = tuple(s for s in pool if len(words(s)) <= MAX_WORDS_PER_S * seconds)
            pool = fit if len(fit) >= count else pool
        if not pool:
            return ()
        step = max(1, len(pool) // max(1, count))
        return tuple(pool[(variant + k * step) % len(pool)] for k in range(min(count, len(pool))))


def read_lines(path: Path) -> tuple[str, ...]:
    out = []
    for raw in path.read_text(encoding="utf-8").splitlines():
        line = raw.strip()
        if line and not line.startswith("#"):
            out.append(line)
    return tuple(out)


def parse_types(path: Path) -> tuple[dict[str, TypeText], dict[str, str]]:
    types: dict[str, TypeText] = {}
    aliases: dict[str, str] = {}
    for n, line in enumerate(read_lines(path), start=1):
        parts = [p.strip() for p in line.split("|")]
        if len(parts) != 3 or not re.fullmatch(r"[A-Z][A-Z0-9_]*", parts[0]):
            raise ValueError(f"{path.name}, entry {n}: expected 'TYPE | meaning | keywords', got {line!r}")
        name, meaning, keys = parts
        found = _MERGED.search(meaning)
        merged = tuple(m.strip() for m in found.group(1).split(",")) if found else ()
        description = _MERGED.sub(" ", meaning).strip()
        description = description[0].upper() + description[1:] + ("" if description.endswith((".", "?", "!")) else ".")
        if name in types:
            raise ValueError(f"{path.name}: type {name} listed twice")
        types[name] = TypeText(name, description, tuple(k.strip() for k in keys.split(",") if k.strip()), merged)
        for m in merged:
            if m != name:
                aliases[m] = name
    return types, aliases


def parse_beat2(path: Path) -> tuple[Beat2Sentence, ...]:
    raw = json.loads(path.read_text(encoding="utf-8"))
    out = []
    for s in raw["sentences"]:
        labels = tuple(Beat2Label(int(lab["word"]), str(lab.get("text", "")), str(lab["type"])) for lab in s["labels"])
        first, last = (int(w) for w in s["words"])
        out.append(Beat2Sentence(float(s["start"]), float(s["end"]), first, last, str(s["text"]), labels))
    return tuple(out)


def load_texts(data_dir: Path = DATA_DIR) -> LibraryTexts:
    """Types with their sentences, the neutral sentences and the BEAT2 labels (those present)."""
    types, aliases = parse_types(data_dir / "types.txt")
    folder = data_dir / "sentences"
    for name, t in types.items():
        path = folder / f"{name}.txt"
        if path.exists():
            types[name] = TypeText(t.name, t.description, t.keywords, t.merged, read_lines(path))
    neutral_path, beat2_path = data_dir / "neutral.txt", data_dir / "beat2_labels.json"
    neutral = read_lines(neutral_path) if neutral_path.exists() else ()
    beat2 = parse_beat2(beat2_path) if beat2_path.exists() else ()
    return LibraryTexts(types, neutral, beat2, aliases)


def problems(texts: LibraryTexts, data_dir: Path = DATA_DIR) -> list[str]:
    """Every way the texts break the rules; empty when they are fit to build and train on."""
    out = []
    folder = data_dir / "sentences"
    known = {p.stem for p in folder.glob("*.txt")} if folder.exists() else set()
    out += [f"sentences/{k}.txt names no type in types.txt" for k in sorted(known - set(texts.types))]
    seen: dict[str, str] = {}
    for name, t in texts.types.items():
        if name not in known:
            out.append(f"{name}: no sentences/{name}.txt")
            continue
        distinct = set(t.sentences)
        # A repeat counts once in training and twice in the held-out split's arithmetic: say it.
        out += [f"{name}: sentence repeated in sentences/{name}.txt: {s!r}" for s, n in Counter(t.sentences).items() if n > 1]
        if len(distinct) < MIN_SENTENCES:
            out.append(f"{name}: {len(distinct)} distinct sentences, at least {MIN_SENTENCES} wanted")
        share = sum(t.is_paraphrase(s) for s in distinct) / max(1, len(distinct))
        if share < MIN_PARAPHRASE_SHARE:
            out.append(f"{name}: {share:.0%} of sentences avoid every keyword, at least a third wanted")
        for s in distinct:
            key = s.lower()
            if key in seen and seen[key] != name:
                out.append(f"{name}: sentence also under {seen[key]}: {s!r}")
            seen.setdefault(key, name)
    out += [f"neutral.txt: sentence repeated: {s!r}" for s, n in Counter(texts.neutral).items() if n > 1]
    if len(set(texts.neutral)) < MIN_NEUTRAL:
        out.append(f"neutral.txt: {len(set(texts.neutral))} distinct sentences, at least {MIN_NEUTRAL} wanted")
    out += [f"neutral.txt: also a {seen[s.lower()]} sentence: {s!r}" for s in texts.neutral if s.lower() in seen]
    for sent in texts.beat2:
        out += [f"beat2_labels.json: unknown type {lab.type} on word {lab.word}" for lab in sent.labels
                if lab.type not in texts.types]
        out += [f"beat2_labels.json: word {lab.word} outside its sentence" for lab in sent.labels
                if not sent.first_word <= lab.word <= sent.last_word]
    return out


_SIDE_WORDS = {"left": "right", "right": "left", "Left": "Right", "Right": "Left", "LEFT": "RIGHT", "RIGHT": "LEFT"}
_SIDE_RE = re.compile(r"\b(left|right|Left|Right|LEFT|RIGHT)\b")


def swap_sides(text: str) -> str:
    """Left <-> right in a word-respecting way (``WAVE_LEFT_HAND`` and "left hand" alike)."""
    text = text.replace("_LEFT_", "_\x00L_").replace("_RIGHT_", "_LEFT_").replace("_\x00L_", "_RIGHT_")
    return _SIDE_RE.sub(lambda m: _SIDE_WORDS[m.group(0)], text)
