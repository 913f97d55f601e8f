"""Run-time retrieval: sliding windows over a transcript, matched against the library (numpy + onnxruntime).

Each window of consecutive words is encoded like a training query (its audio features
normalised over the window, the window's words as frame-aligned MiniLM word features, its
text's pooled sentence embedding, which types' keywords it mentions). The learned score
decides: the best unit by segment cosine (less its hubness correction) is a candidate only
where it beats the model's no-gesture point by the margin chosen on held-out data.

Placement follows the paper: the unit's one-third point lands on the matched word (the word
carrying one of the unit's keywords, else the content word whose frames best match the unit's
frames there, not an article or a pronoun; any word in a window of function words only, "after
you"), so the gesture starts before the word. A keyword that a negator precedes ("not that
tired") places nothing, unless the type is itself a negation (its keywords hold a negator: NO,
NOT_ME, DONT_LIKE). Only a keyword: a unit matched by the sentence's meaning was trained on
negated sentences of its type ("don't worry" is CALM_DOWN); a first version that reached those
too, and dropped windows of function words only, cost 7 held-out sentences their gesture, this
one 2 (benchmarks/bench_placement_rules.py). At most one unit plays at a time, with a minimum
gap between units, best candidates first. Which hand plays is chosen here, not by the
retriever: mirror images are one type, and a one-hand unit is swapped for its mirrored twin
where a deictic word names the other side ("on the left") or, otherwise, so that consecutive
one-hand gestures alternate hands.

A streamed take asks about the same windows again as its words arrive: a window's verdict can be
kept in a per-take ``WindowCache`` (keyed by its words, their times and the feature frames it reads,
so a verdict is reused only where nothing it read has changed).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.library.texts import forms, words
from gesticulate.paths import MODELS_DIR
from gesticulate.text.encoder import DEFAULT_DIR as TEXT_DEFAULT_DIR
from gesticulate.text.encoder import TextEncoder
from gesticulate.text.english import NEGATORS, is_function_word, negated
from gesticulate.text.frames import frame_word_vectors
from gesticulate.transcript.words import Word, normalize_word

DEFAULT_DIR = MODELS_DIR / "retrieval"
WINDOW_WORDS = (3, 5, 7)
TAIL_S = 0.3  # audio kept after the window's last word (training clips end in a short silence)
MIN_GAP_S = 1.5  # between one unit's end and the next one's start
SIDE_WORDS = {"left": "left", "right": "right"}
TEXT_DIR = "text"  # the model's own tuned MiniLM (retrieval/text_tuning.py), beside its encoders
HEAD_NPZ = "head.npz"  # in TEXT_DIR: the tuning's classifier over the types and no gesture (evaluation only)


@dataclass(frozen=True)
class Placement:
    unit: str
    type: str
    start: float  # seconds: where the unit's first frame goes
    end: float
    word: int  # index of the matched word in the transcript
    word_text: str
    score: float  # the unit's score less the no-gesture score


@dataclass(frozen=True)
class _Verdict:
    unit: int
    score: float  # over the no-gesture score
    word: int  # the matched word, in its window
    keyword: bool  # whether that word is one of the unit's type's keywords


# A window (its words with their times, the feature frames it reads) -> its verdict. The int8 MiniLM is run on
# one window at a time: it quantises by the range over its whole batch, so a batched window scores differently
# (on the BEAT2 take 2 of 8 placements moved).
WindowCache = dict[tuple[object, ...], _Verdict | None]


def _feature_span(n_features: int, t0: float, t1: float) -> tuple[int, int]:
    """The feature frames a window [t0, t1) reads, of the ``n_features`` analysed so far."""
    f0 = int(np.floor(t0 * FPS))
    return f0, max(f0 + 8, min(n_features, int(np.ceil(t1 * FPS))))


class KeywordIndex:
    """Which types' keywords (words or phrases, with their regular inflections) a list of words mentions."""

    def __init__(self, type_keywords: list[tuple[str, ...]]) -> None:
        self.n = len(type_keywords)
        self._phrases: list[tuple[int, list[frozenset[str]]]] = []
        self._by_first: dict[str, list[tuple[int, list[frozenset[str]]]]] = {}  # any form of a phrase's first word
        for t, kws in enumerate(type_keywords):
            for k in kws:
                toks = words(k)
                if toks:
                    phrase = (t, [forms(w) for w in toks])
                    self._phrases.append(phrase)
                    for f in phrase[1][0]:
                        self._by_first.setdefault(f, []).append(phrase)

    def hits(self, said: list[str]) -> NDArray[np.float32]:
        ws = words(" ".join(said))
        out = np.zeros(self.n, np.float32)
        for i, w in enumerate(ws):
            for t, phrase in self._by_first.get(w, ()):
                if i + len(phrase) <= len(ws) and all(ws[i + j] in f for j, f in enumerate(phrase)):
                    out[t] = 1.0
        return out

    def word_matches(self, word: str, t: int) -> bool:
        w = words(word)
        return bool(w) and any(len(p) == 1 and w[0] in p[0] for tt, p in self._phrases if tt == t)


@dataclass
class SpeechQueryEncoder:
    """The exported speech tower; also the evaluation's encoder for ablation models."""

    onnx_path: Path
    threads: int = 1
    _sess: object = field(init=False, repr=False)
    _inputs: set[str] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = self.threads
        self._sess = ort.InferenceSession(str(self.onnx_path), opts, providers=["CPUExecutionProvider"])
        # An ablation without the audio (or sentence, or keyword) branch exports without that input.
        self._inputs = {i.name for i in self._sess.get_inputs()}  # type: ignore[attr-defined]

    def encode(self, audio: NDArray, text: NDArray, sentence: NDArray,
               keywords: NDArray | None = None) -> tuple[NDArray, NDArray]:
        """audio (T, 44) normalised, text (T, 384), sentence (384,), keywords (K,) -> frames (T, F), segment (S,)."""
        feed = {"audio": audio[None].astype(np.float32), "text": text[None].astype(np.float32),
                "sentence": sentence[None].astype(np.float32)}
        if keywords is not None:
            feed["keywords"] = keywords[None].astype(np.float32)
        frames, seg = self._sess.run(None, {k: v for k, v in feed.items() if k in self._inputs})  # type: ignore[attr-defined]
        return frames[0], seg[0]


@dataclass
class Retriever:
    model_dir: Path = DEFAULT_DIR
    threads: int = 1
    margin: float | None = None  # over the no-gesture score; defaults to the one saved beside the model
    # Only units whose keywords are spoken in the window compete. Off: the learned score decides
    # (models/retrieval/README.md has both rows).
    keyword_gate: bool = False
    min_gap: float = MIN_GAP_S
    # A negated keyword places nothing, and a unit anchors on a content word where its window has one (the header);
    # False: the rules' baseline (benchmarks/bench_placement_rules.py).
    word_rules: bool = True
    # The MiniLM encoder to share (default: load models/text); a model with its own tuned MiniLM (``TEXT_DIR``)
    # encodes its windows with that one instead.
    encoder: TextEncoder | None = None
    speech: SpeechQueryEncoder = field(init=False, repr=False)
    segment: NDArray[np.float32] = field(init=False, repr=False)
    anchor: NDArray[np.float32] = field(init=False, repr=False)
    hub: NDArray[np.float32] = field(init=False, repr=False)
    null: NDArray[np.float32] = field(init=False, repr=False)
    type_points: NDArray[np.float32] | None = field(init=False, repr=False)
    units: list[dict] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from gesticulate.text.encoder import default_encoder

        self.speech = SpeechQueryEncoder(self.model_dir / "speech_encoder.onnx", self.threads)
        with np.load(self.model_dir / "library_embeddings.npz") as z:
            self.segment = z["segment"].astype(np.float32)
            self.anchor = z["anchor"].astype(np.float32)
            self.hub = z["hub"].astype(np.float32)
            self.null = z["null"].astype(np.float32)
            self.type_points = z["types"].astype(np.float32) if "types" in z.files else None
        doc = json.loads((self.model_dir / "library_units.json").read_text())
        self.units = doc["units"]
        self.types = doc["types"]
        self.type_index = {t["name"]: i for i, t in enumerate(self.types)}
        if self.margin is None:
            self.margin = float(json.loads((self.model_dir / "threshold.json").read_text())["margin"])
        self.text = model_text_encoder(self.model_dir, self.threads) or self.encoder or default_encoder()
        self.keywords = KeywordIndex([tuple(t["keywords"]) for t in self.types])
        self._unit_type = np.array([self.type_index[u["type"]] for u in self.units])
        # Types that show a negation themselves: a negator before their word is what they show.
        self._negating = {t["name"] for t in self.types if any(w in NEGATORS for k in t["keywords"] for w in words(k))}
        self._doc = {u["id"]: u for u in self.units}

    def spoken_units(self, said: list[Word]) -> NDArray[np.bool_]:
        """Units one of whose type's keywords (a word or a phrase, inflected) is spoken in ``said``."""
        return self.keywords.hits([w.text for w in said])[self._unit_type] > 0

    def query(self, said: list[Word], features: NDArray, t0: float, t1: float) -> tuple[NDArray, NDArray, int]:
        """Encode the window [t0, t1) of the utterance's (frames, 44) raw features; returns frames, segment, first frame."""
        from gesticulate.audio.features import normalize

        f0, f1 = _feature_span(len(features), t0, t1)
        audio = features[f0:f1]
        if len(audio) == 0:  # words past the features analysed so far (a live stream): no audio evidence
            audio = np.zeros((8, features.shape[1]), np.float32)
        elif len(audio) < 8:
            audio = np.pad(audio, ((0, 8 - len(audio)), (0, 0)), mode="edge")
        toks = [normalize_word(w.text) for w in said]
        sent, vecs = self.text.embed_with_words(toks)
        local = [Word(t, w.start - f0 / FPS, w.end - f0 / FPS) for t, w in zip(toks, said, strict=True)]
        text = frame_word_vectors(local, vecs, len(audio), FPS)
        frames, seg = self.speech.encode(normalize(audio), text, sent, self.keywords.hits(toks))
        return frames, seg, f0

    def scores(self, seg: NDArray) -> tuple[NDArray, float]:
        """Per unit, the hubness-corrected cosine plus its type point's cosine; and the no-gesture score."""
        s = self.segment @ seg - self.hub
        if self.type_points is not None:
            s = s + (self.type_points @ seg)[self._unit_type]
        return s, float(self.null @ seg)

    def retrieve(self, said: list[Word], audio: NDArray, sr: int = 16000) -> list[Placement]:
        from gesticulate.audio.features import audio_features

        spoken = [w for w in said if normalize_word(w.text)]
        if not spoken:
            return []
        feats = audio_features(np.asarray(audio, np.float32), sr)
        return self.retrieve_features(spoken, feats)

    def candidates(self, said: list[Word], feats: NDArray, cache: WindowCache | None = None) -> list[Placement]:
        """Every window's best unit where it beats no gesture; each window's verdict kept in ``cache`` (a stream
        asks again about words it asked about before)."""
        cands: list[Placement] = []
        tokens = [normalize_word(w.text) for w in said]
        for n in WINDOW_WORDS:
            for s in range(0, max(1, len(said) - n + 1)):
                win = said[s : s + n]
                span = _feature_span(len(feats), win[0].start, win[-1].end + TAIL_S)
                key = (tuple((w.text, w.start, w.end) for w in win), span)
                if cache is not None and key in cache:
                    verdict = cache[key]
                else:
                    verdict = self._judge(win, feats)
                    if cache is not None:
                        cache[key] = verdict
                if verdict is None:
                    continue
                u = self.units[verdict.unit]
                if self.word_rules and verdict.keyword and u["type"] not in self._negating and negated(tokens, s + verdict.word):
                    continue
                dur = u["frames"] / u["fps"]
                w = said[s + verdict.word]
                start = max(0.0, w.start - dur / 3)
                cands.append(Placement(u["id"], u["type"], start, start + dur, s + verdict.word, w.text, verdict.score))
        return cands

    def _judge(self, win: list[Word], feats: NDArray) -> _Verdict | None:
        """The window's best unit, its score over no gesture and its matched word; None where no unit wins."""
        spoken = self.spoken_units(win) if self.keyword_gate else None
        if spoken is not None and not spoken.any():
            return None  # no unit could win this window: skip the encoders
        frames, seg, f0 = self.query(win, feats, win[0].start, win[-1].end + TAIL_S)
        scores, null = self.scores(seg)
        if spoken is not None:
            scores = np.where(spoken, scores, -np.inf)
        best = int(np.argmax(scores))
        score = float(scores[best]) - null
        if score < (self.margin or 0.0):
            return None
        word, keyword = self._matched_word(win, frames, f0, best)
        return _Verdict(best, score, word, keyword)

    def retrieve_features(self, said: list[Word], feats: NDArray, cache: WindowCache | None = None) -> list[Placement]:
        """The units to play: candidates best first, none overlapping another or closer than ``min_gap``."""
        chosen: list[Placement] = []
        for c in sorted(self.candidates(said, feats, cache), key=lambda p: -p.score):
            if all(c.end + self.min_gap <= o.start or c.start >= o.end + self.min_gap for o in chosen):
                chosen.append(c)
        return choose_hands(sorted(chosen, key=lambda p: p.start), said, self._doc)

    def _matched_word(self, win: list[Word], frames: NDArray, f0: int, unit: int) -> tuple[int, bool]:
        """The word carrying the unit's type's keyword (and True), else the content word, or in a window of function
        words only any word, whose frames best match the unit's anchor frames (and False)."""
        t = int(self._unit_type[unit])
        for i, w in enumerate(win):
            if self.keywords.word_matches(w.text, t):
                return i, True
        anchor = self.anchor[unit].mean(0)
        content = [i for i, w in enumerate(win) if not (self.word_rules and is_function_word(normalize_word(w.text)))]
        candidates = content or list(range(len(win)))
        best, best_score = candidates[0], -np.inf
        for i in candidates:
            w = win[i]
            a = max(0, int(w.start * FPS) - f0)
            b = min(len(frames), max(a + 1, int(np.ceil(w.end * FPS)) - f0))
            if a >= len(frames):
                continue
            score = float((frames[a:b] @ anchor).mean())
            if score > best_score:
                best, best_score = i, score
        return best, False


def model_text_encoder(model_dir: Path, threads: int = 1) -> TextEncoder | None:
    """The model's own tuned text encoder, or None where it reads the shared MiniLM's features.

    Tuning changes the weights only: the tokenizer is the shared MiniLM's (``models/text``), not a copy.
    """
    folder = model_dir / TEXT_DIR
    return TextEncoder(folder, threads, tokenizer_dir=TEXT_DEFAULT_DIR) if folder.is_dir() else None


def choose_hands(placed: list[Placement], said: list[Word], units: dict[str, dict]) -> list[Placement]:
    """A one-hand unit plays on the side a nearby deictic word names, else on the other hand from the previous
    one-hand gesture; its mirrored twin (``units[id]["twin"]``) is the same gesture on the other hand."""
    out, last = [], None
    for p in placed:
        u = units[p.unit]
        twin, side = u.get("twin"), u.get("side")
        if twin is None or side not in ("left", "right"):
            out.append(p)
            continue
        near = [normalize_word(w.text) for w in said[max(0, p.word - 2) : p.word + 3]]
        named = next((SIDE_WORDS[w] for w in near if w in SIDE_WORDS), None)
        want = named or ("left" if last == "right" else "right" if last == "left" else side)
        if want != side:
            p = replace(p, unit=twin)
            side = want
        out.append(p)
        last = side
    return out
