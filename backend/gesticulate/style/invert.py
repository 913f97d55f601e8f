"""Prompt inversion for automatic gamma (METHOD.md 3.3.4): the style words turned into their opposites.

Rules, in place of a tagger and a dependency parser (neither installs offline here):
- a negation ("not", "no", "never", "n't", "without") is stripped together with its scope
  ending at a clause break, and the words it governed are kept as they are
  ("not happy" -> "happy");
- otherwise each adjective or adverb (a word WordNet knows mostly as one) is replaced by
  its first WordNet antonym, directly or through a satellite's head (relaxed -> tense);
- an adjective without an antonym gets "not " in front, a word "un-X" with none becomes X;
- a prompt with no such word tries words that can be modifiers at all ("giant" -> "little"),
  and failing that is negated as a whole ("not like a robot"); "not-X" (Bandai's label) gives X.
"""

from __future__ import annotations

import re

from gesticulate.style.wordnet import WordNet, default_wordnet

NEGATIONS = frozenset({"not", "no", "never", "without", "n't", "nor"})
CLAUSE_BREAKS = frozenset({",", ".", ";", ":", "!", "?", "but", "and", "or", "yet", "though", "although"})
# Function words and degree modifiers that WordNet happens to list as adjectives or adverbs
# ("like" -> "unlike", "little" -> "big") but that carry no style of their own.
_KEEP_TEXT = (
    "a an the like as and or but so very really quite rather somewhat slightly extremely too more less "
    "much most least bit little kind sort of in on at to for with from by is are am was were be been "
    "being i you he she it we they me my your his her its our their this that these those just also all "
    "some any each every then than here there now always sometimes often one"
)
KEEP = frozenset(_KEEP_TEXT.split())
_TOKEN = re.compile(r"n't|[A-Za-z]+(?:-[A-Za-z]+)*|[^\sA-Za-z]")


def _tokens(prompt: str) -> list[str]:
    # "isn't" -> "is", "n't"; "can't" -> "ca", "n't" would lose the verb, so repair the common ones.
    text = re.sub(r"\b(can|won|shan)'t\b", lambda m: {"can": "can", "won": "will", "shan": "shall"}[m.group(1)] + " n't", prompt)
    text = re.sub(r"(\w)n't\b", r"\1 n't", text)
    return _TOKEN.findall(text)


def _is_style_word(wn: WordNet, word: str) -> bool:
    w = word.lower()
    if w in KEEP or w in NEGATIONS or (not w.isalpha() and "-" not in w):
        return False
    n_mod = len(wn.synsets(w, "a")) + len(wn.synsets(w, "r"))
    return n_mod > 0 and n_mod >= len(wn.synsets(w, "n"))


def _opposite(wn: WordNet, word: str) -> str:
    w = word.lower()
    for pos in ("a", "r"):
        ants = wn.antonyms(w, pos)
        if ants:
            return ants[0]
    if w.startswith("un") and (wn.synsets(w[2:], "a") or wn.synsets(w[2:], "r")):
        return w[2:]
    return f"not {w}"


def _join(tokens: list[str]) -> str:
    out = ""
    for tok in tokens:
        out += tok if not out or re.fullmatch(r"[^\w]", tok) else " " + tok
    return out


def invert_prompt(prompt: str, wordnet: WordNet | None = None) -> str:
    wn = wordnet or default_wordnet()
    tokens = _tokens(prompt)
    out: list[str] = []
    changed = False
    in_scope = False
    for tok in tokens:
        low = tok.lower()
        if low in NEGATIONS:
            in_scope, changed = True, True
            continue
        if low.startswith("not-"):  # Bandai's "not-confident"
            out.append(low[4:])
            changed = True
            continue
        if low in CLAUSE_BREAKS:
            in_scope = False
            out.append(tok)
            continue
        if in_scope:
            out.append(tok)
        elif _is_style_word(wn, low):
            out.append(_opposite(wn, low))
            changed = True
        else:
            out.append(tok)
    if not changed:
        # No word is mainly a modifier: try those that can be one at all ("giant").
        for i, tok in enumerate(out):
            low = tok.lower()
            can_modify = bool(wn.synsets(low, "a") or wn.synsets(low, "r"))
            if low not in KEEP and can_modify and wn.antonyms(low, "a") + wn.antonyms(low, "r"):
                out[i] = _opposite(wn, low)
                changed = True
    text = _join(out)
    return text if changed else f"not {text}"
