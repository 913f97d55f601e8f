"""Run-time retrieval: sliding windows over a transcript, matched against the library (numpy + onnxruntime).

Each window of consecutive words is encoded like a training query (its audio features
normalised over the window, the window's words as frame-aligned MiniLM word features, its
text's pooled sentence embedding); the best unit by segment cosine is a candidate when it
clears the threshold chosen on held-out data (scores are cosines less each unit's hubness
correction, ``evaluate.hub_bias``). Candidates are taken greedily by score
without overlap, and each is placed so that its one-third point lands on the matched word
(the word carrying one of the unit's keywords, else the word whose frames best match the
unit's frames there), i.e. the gesture starts before the word.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.paths import MODELS_DIR
from gesticulate.text.encoder import TextEncoder
from gesticulate.text.frames import frame_word_vectors
from gesticulate.transcript.words import Word, normalize_word

DEFAULT_DIR = MODELS_DIR / "retrieval"
WINDOW_WORDS = (3, 5, 7)
TAIL_S = 0.3  # audio kept after the window's last word (training clips end in a short silence)


@dataclass(frozen=True)
class Placement:
    unit: str
    type: str
    start: float  # seconds: where the unit's first frame goes
    end: float
    word: int  # index of the matched word in the transcript
    word_text: str
    score: float


def _stem(w: str) -> str:
    w = normalize_word(w)
    for suf in ("ing", "ed", "es", "s"):
        if len(w) > len(suf) + 2 and w.endswith(suf):
            return w[: -len(suf)]
    return w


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
        # An ablation without the audio (or sentence) branch exports without that input.
        self._inputs = {i.name for i in self._sess.get_inputs()}

    def encode(self, audio: NDArray, text: NDArray, sentence: NDArray) -> tuple[NDArray, NDArray]:
        """audio (T, 44) normalised, text (T, 384), sentence (384,) -> frames (T, F), segment (S,)."""
        feed = {"audio": audio[None].astype(np.float32), "text": text[None].astype(np.float32),
                "sentence": sentence[None].astype(np.float32)}
        frames, seg = self._sess.run(None, {k: v for k, v in feed.items() if k in self._inputs})
        return frames[0], seg[0]


@dataclass
class Retriever:
    model_dir: Path = DEFAULT_DIR
    threads: int = 1
    threshold: float | None = None  # defaults to the one saved beside the model
    # Only units whose keywords are spoken in the window compete (the learned score ranks them).
    # Measured: the learned model alone ranks the right type first for 12.6 % of held-out queries,
    # keyword matching alone for 24.8 % (models/retrieval/README.md); gated, a placement needs both.
    keyword_gate: bool = True
    encoder: TextEncoder | None = None  # the MiniLM encoder to share; default: load models/text
    speech: SpeechQueryEncoder = field(init=False, repr=False)
    segment: NDArray[np.float32] = field(init=False, repr=False)
    anchor: NDArray[np.float32] = field(init=False, repr=False)
    hub: NDArray[np.float32] = field(init=False, repr=False)
    units: list[dict] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from gesticulate.text.encoder import default_encoder

        self.speech = SpeechQueryEncoder(self.model_dir / "speech_encoder.onnx", self.threads)
        with np.load(self.model_dir / "library_embeddings.npz") as z:
            self.segment = z["segment"].astype(np.float32)
            self.anchor = z["anchor"].astype(np.float32)
            self.hub = z["hub"].astype(np.float32)
        self.units = json.loads((self.model_dir / "library_units.json").read_text())
        if self.threshold is None:
            doc = json.loads((self.model_dir / "threshold.json").read_text())
            self.threshold = float(doc["threshold"])
        self.text = self.encoder if self.encoder is not None else default_encoder()
        self._keywords = [{_stem(k) for k in u["keywords"]} for u in self.units]
        self._by_phrase: dict[tuple[str, ...], list[int]] = {}
        for i, u in enumerate(self.units):
            for k in u["keywords"]:
                self._by_phrase.setdefault(tuple(_stem(t) for t in k.split()), []).append(i)

    def spoken_units(self, words: list[Word]) -> NDArray[np.bool_]:
        """Units one of whose keywords (a word or a phrase, stemmed) is spoken in ``words``."""
        stems = [_stem(w.text) for w in words]
        grams = {tuple(stems[i : i + n]) for n in (1, 2, 3) for i in range(len(stems) - n + 1)}
        mask = np.zeros(len(self.units), bool)
        for g in grams & self._by_phrase.keys():
            mask[self._by_phrase[g]] = True
        return mask

    def query(self, words: list[Word], features: NDArray, t0: float, t1: float) -> tuple[NDArray, NDArray, int]:
        """Encode the window [t0, t1) of the utterance's (frames, 44) raw features; returns frames, segment, first frame."""
        from gesticulate.audio.features import normalize

        f0 = int(np.floor(t0 * FPS))
        f1 = max(f0 + 8, min(len(features), int(np.ceil(t1 * FPS))))
        audio = features[f0:f1]
        if len(audio) < 8:
            audio = np.pad(audio, ((0, 8 - len(audio)), (0, 0)), mode="edge")
        toks = [normalize_word(w.text) for w in words]
        sent, vecs = self.text.embed_with_words(toks)
        local = [Word(t, w.start - f0 / FPS, w.end - f0 / FPS) for t, w in zip(toks, words, strict=True)]
        text = frame_word_vectors(local, vecs, len(audio), FPS)
        frames, seg = self.speech.encode(normalize(audio), text, sent)
        return frames, seg, f0

    def retrieve(self, words: list[Word], audio: NDArray, sr: int = 16000) -> list[Placement]:
        from gesticulate.audio.features import audio_features

        spoken = [w for w in words if normalize_word(w.text)]
        if not spoken:
            return []
        feats = audio_features(np.asarray(audio, np.float32), sr)
        return self.retrieve_features(spoken, feats)

    def retrieve_features(self, words: list[Word], feats: NDArray) -> list[Placement]:
        cands: list[Placement] = []
        for n in WINDOW_WORDS:
            for s in range(0, max(1, len(words) - n + 1)):
                win = words[s : s + n]
                spoken = self.spoken_units(win) if self.keyword_gate else None
                if spoken is not None and not spoken.any():
                    continue  # no unit could win this window: skip the encoders
                frames, seg, f0 = self.query(win, feats, win[0].start, win[-1].end + TAIL_S)
                scores = self.segment @ seg - self.hub  # hubness-corrected cosine, as evaluated
                if spoken is not None:
                    scores = np.where(spoken, scores, -np.inf)
                best = int(np.argmax(scores))
                if scores[best] < self.threshold:
                    continue
                k = self._matched_word(win, frames, f0, best)
                u = self.units[best]
                dur = u["frames"] / u["fps"]
                w = words[s + k]
                start = max(0.0, w.start - dur / 3)
                cands.append(Placement(u["id"], u["type"], start, start + dur, s + k, w.text, float(scores[best])))
        chosen: list[Placement] = []
        for c in sorted(cands, key=lambda p: -p.score):
            if all(c.end <= o.start or c.start >= o.end for o in chosen):
                chosen.append(c)
        return sorted(chosen, key=lambda p: p.start)

    def _matched_word(self, win: list[Word], frames: NDArray, f0: int, unit: int) -> int:
        for i, w in enumerate(win):
            if _stem(w.text) in self._keywords[unit]:
                return i
        anchor = self.anchor[unit].mean(0)
        best, best_score = 0, -np.inf
        for i, w in enumerate(win):
            a = max(0, int(w.start * FPS) - f0)
            b = min(len(frames), max(a + 1, int(np.ceil(w.end * FPS)) - f0))
            if a >= len(frames):
                continue
            score = float((frames[a:b] @ anchor).mean())
            if score > best_score:
                best, best_score = i, score
        return best
