"""A small reader of the WordNet database files Debian installs (``wordnet-base``, /usr/share/wordnet).

nltk's corpus loader wants a ``lexnames`` file that Debian does not ship (and refuses paths
outside its data folders), so this reads the plain ``index.*``/``data.*`` files itself: only what
prompt inversion needs, adjective and adverb antonyms, directly or through a satellite's head.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

DEFAULT_ROOT = Path("/usr/share/wordnet")
POS_FILES = {"a": "adj", "r": "adv", "n": "noun", "v": "verb"}


@dataclass(frozen=True)
class Synset:
    offset: int
    pos: str  # a, s (satellite adjective), r, n, v
    words: tuple[str, ...]
    pointers: tuple[tuple[str, int, str, int, int], ...]  # symbol, offset, pos, source word, target word (1-based; 0 = all)


@dataclass
class WordNet:
    root: Path = DEFAULT_ROOT
    _index: dict[str, dict[str, list[int]]] = field(default_factory=dict, init=False, repr=False)
    _exceptions: dict[str, dict[str, str]] = field(default_factory=dict, init=False, repr=False)
    _cache: dict[tuple[str, int], Synset] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not (self.root / "index.adj").is_file():
            raise FileNotFoundError(f"no WordNet database in {self.root}: apt-get install wordnet-base wordnet-sense-index")
        for pos, name in POS_FILES.items():
            table: dict[str, list[int]] = {}
            with (self.root / f"index.{name}").open(encoding="utf-8") as f:
                for line in f:
                    if line.startswith(" "):
                        continue  # licence header
                    parts = line.split()
                    n_synsets, n_ptrs = int(parts[2]), int(parts[3])
                    offsets = parts[4 + n_ptrs + 2 :]
                    table[parts[0]] = [int(o) for o in offsets[:n_synsets]]
            self._index[pos] = table
            exc = self.root / f"{name}.exc"
            self._exceptions[pos] = {}
            if exc.is_file():
                for line in exc.read_text(encoding="utf-8").splitlines():
                    parts = line.split()
                    if len(parts) >= 2:
                        self._exceptions[pos][parts[0]] = parts[1]

    def lemma(self, word: str, pos: str) -> str | None:
        """The base form WordNet lists (exceptions, then the comparative/superlative endings), or None."""
        w = word.lower().replace(" ", "_")
        table = self._index[pos]
        if w in table:
            return w
        if w in self._exceptions[pos]:
            return self._exceptions[pos][w]
        if pos == "a":
            for suffix, repl in (("est", ""), ("er", ""), ("est", "e"), ("er", "e")):
                if w.endswith(suffix) and w[: -len(suffix)] + repl in table:
                    return w[: -len(suffix)] + repl
        return None

    def _synset(self, pos: str, offset: int) -> Synset:
        key = (pos, offset)
        if key not in self._cache:
            with (self.root / f"data.{POS_FILES[pos]}").open("rb") as f:
                f.seek(offset)
                line = f.readline().decode("utf-8")
            parts = line.split(" | ")[0].split()
            n_words = int(parts[3], 16)
            words = tuple(parts[4 + 2 * i].split("(")[0].lower() for i in range(n_words))
            at = 4 + 2 * n_words
            n_ptr = int(parts[at])
            ptrs = []
            for i in range(n_ptr):
                sym, off, p, st = parts[at + 1 + 4 * i : at + 5 + 4 * i]
                ptrs.append((sym, int(off), "a" if p == "s" else p, int(st[:2], 16), int(st[2:], 16)))
            self._cache[key] = Synset(offset, parts[2], words, tuple(ptrs))
        return self._cache[key]

    def synsets(self, word: str, pos: str) -> list[Synset]:
        base = self.lemma(word, pos)
        return [self._synset(pos, o) for o in self._index[pos].get(base, [])] if base else []

    def antonyms(self, word: str, pos: str) -> list[str]:
        """Antonyms in sense order: direct ones first, then those of a satellite's head adjective."""
        base = self.lemma(word, pos)
        if base is None:
            return []
        direct: list[str] = []
        via_head: list[str] = []
        for ss in self.synsets(base, pos):
            me = ss.words.index(base) + 1 if base in ss.words else 0
            for sym, off, p, src, dst in ss.pointers:
                if sym == "!" and src in (0, me):
                    target = self._synset(p, off)
                    direct.append(target.words[dst - 1] if dst else target.words[0])
            if ss.pos == "s":
                for sym, off, p, _, _ in ss.pointers:
                    if sym != "&":
                        continue
                    head = self._synset(p, off)
                    for hsym, hoff, hp, _, hdst in head.pointers:
                        if hsym == "!":
                            target = self._synset(hp, hoff)
                            via_head.append(target.words[hdst - 1] if hdst else target.words[0])
        seen: list[str] = []
        for w in direct + via_head:
            w = w.replace("_", " ")
            if w not in seen:
                seen.append(w)
        return seen


@lru_cache(maxsize=2)
def default_wordnet(root: str = str(DEFAULT_ROOT)) -> WordNet:
    return WordNet(Path(root))
