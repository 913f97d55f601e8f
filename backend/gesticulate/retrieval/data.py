"""The retrieval data set: every written sentence of the library's texts, spoken by espeak-ng, beside the units.

Speech clips are per sentence, not per unit: each type's >= 30 written sentences and the neutral
sentences (which deserve no gesture: the null class). At training time a clip is paired with a
unit of its type and its features are stretched to the unit's length, which is what the
library's "rate tuned to the motion" does in the waveform. Held-out split, both ways at once:
per type (and for the neutral sentences) ceil(25 %) of the sentences, ranked by a stable hash,
are test sentences never heard in training, spoken by a voice training never hears. Training
clips rotate over the three other voices with pitch jitter and a speaking rate of 140-200 wpm.

Audio is cached under ``build/retrieval-audio/``, features under ``build/retrieval/``. Word times
inside synthetic speech are not known; words are spread over the voiced span in proportion to
their letters (espeak speaks at an even rate). At run time the transcript's word times are used.
"""

from __future__ import annotations

import json
import subprocess
import wave
import zlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.library.speech import VOICES
from gesticulate.motion.motion import Motion
from gesticulate.paths import REPO_ROOT
from gesticulate.transcript.words import Word, normalize_text

BUILD_DIR = REPO_ROOT / "build" / "retrieval"
AUDIO_DIR = REPO_ROOT / "build" / "retrieval-audio"
TRAIN_VOICES = VOICES[:3]
TEST_VOICE = VOICES[3]
TEST_FRACTION = 0.25
NOISE_SNR_DB = 10.0
NULL = ""  # the type of a neutral sentence
RATES = (140, 200)  # words per minute, training clips


@dataclass(frozen=True)
class Item:
    text: str
    type: str  # NULL for a neutral sentence
    voice: str
    pitch: int
    rate: int
    split: str  # "train" or "test"


def _stable(text: str) -> int:
    return zlib.crc32(text.encode())


def held_out(sentences: list[str] | tuple[str, ...]) -> set[str]:
    """The ceil(25 %) of the distinct sentences that rank first by a stable hash."""
    ranked = sorted(set(sentences), key=lambda t: (_stable(t), t))
    k = int(np.ceil(TEST_FRACTION * len(ranked))) if len(ranked) > 1 else 0
    return set(ranked[:k])


def make_items(by_type: dict[str, tuple[str, ...]], neutral: tuple[str, ...]) -> list[Item]:
    items: list[Item] = []
    seen: set[str] = set()
    for kind, sentences in [*sorted(by_type.items()), (NULL, neutral)]:
        test = held_out(sentences)
        for text in sorted(set(sentences)):
            if text.lower() in seen:  # a sentence belongs to one type only
                continue
            seen.add(text.lower())
            h = _stable(text)
            if text in test:
                items.append(Item(text, kind, TEST_VOICE.name, TEST_VOICE.pitch, 165, "test"))
            else:
                v = TRAIN_VOICES[h % len(TRAIN_VOICES)]
                rate = RATES[0] + (h >> 8) % (RATES[1] - RATES[0] + 1)
                items.append(Item(text, kind, v.name, v.pitch + (h >> 16) % 21 - 10, rate, "train"))
    return items


def spread_words(text: str, active: tuple[float, float]) -> list[Word]:
    """Words over [start, end] in proportion to their letters (plus one for the gap after each)."""
    tokens = normalize_text(text)
    if not tokens:
        return []
    weights = np.array([len(t) + 1.0 for t in tokens])
    edges = active[0] + (active[1] - active[0]) * np.concatenate([[0.0], np.cumsum(weights) / weights.sum()])
    return [Word(t, float(edges[i]), float(edges[i + 1])) for i, t in enumerate(tokens)]


def active_span(features: NDArray, fps: float = FPS) -> tuple[float, float]:
    """First and last frame whose log energy is within 3 nats (about 26 dB) of the loudest."""
    from gesticulate.audio.features import energy

    e = energy(features)
    loud = np.flatnonzero(e > e.max() - 3.0)
    if len(loud) == 0:
        return 0.0, len(e) / fps
    return loud[0] / fps, (loud[-1] + 1) / fps


def resample_time(x: NDArray, n: int) -> NDArray:
    """Linear resampling of (T, C) along time to n frames."""
    t = len(x)
    if t == n:
        return x
    src = np.linspace(0.0, 1.0, t)
    dst = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(dst, src, x[:, c]) for c in range(x.shape[1])], axis=1).astype(x.dtype)


def _read_wav(path: Path) -> tuple[NDArray, int]:
    with wave.open(str(path), "rb") as w:
        rate = w.getframerate()
        data = np.frombuffer(w.readframes(w.getnframes()), dtype=np.int16).astype(np.float32) / 32768.0
    return data, rate


def load_speech(path: Path) -> NDArray:
    import librosa

    from gesticulate.audio.features import SAMPLE_RATE

    y, rate = _read_wav(path)
    return librosa.resample(y, orig_sr=rate, target_sr=SAMPLE_RATE) if rate != SAMPLE_RATE else y


def add_noise(y: NDArray, snr_db: float, seed: int) -> NDArray:
    """White noise at ``snr_db`` below the speech's power over its active part."""
    rng = np.random.default_rng(seed)
    loud = y[np.abs(y) > 0.01 * np.abs(y).max()] if np.abs(y).max() > 0 else y
    p = float(np.mean(loud**2)) if len(loud) else 1e-6
    return (y + rng.normal(0.0, np.sqrt(p / 10 ** (snr_db / 10)), len(y))).astype(np.float32)


def audio_path(it: Item) -> Path:
    return AUDIO_DIR / f"{_stable(it.text):08x}_{it.voice.replace('+', '-')}_{it.pitch}_{it.rate}.wav"


def _job(args: tuple[Item, str]) -> tuple[NDArray, NDArray | None]:
    from gesticulate.audio.features import audio_features

    it, espeak = args
    path = audio_path(it)
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        cmd = [espeak, "-v", it.voice, "-p", str(it.pitch), "-s", str(it.rate), "-w", str(path), it.text]
        subprocess.run(cmd, check=True, capture_output=True)
    y = load_speech(path)
    clean = audio_features(y).astype(np.float16)
    noisy = audio_features(add_noise(y, NOISE_SNR_DB, _stable(str(path)))).astype(np.float16) if it.split == "test" else None
    return clean, noisy


def motion_features(motion: Motion) -> NDArray[np.float32]:
    """(T, 52*6 + 4): local joint rotations in 6D, root velocity (cm/frame, /10) and root height (/100)."""
    from gesticulate.motion.rotations import quat_to_6d

    rot = quat_to_6d(motion.rotations).reshape(motion.num_frames, -1)
    root = motion.root_positions
    vel = np.diff(root, axis=0, prepend=root[:1]) / 10.0
    return np.concatenate([rot, vel, root[:, 1:2] / 100.0], axis=1).astype(np.float32)


@dataclass
class RetrievalData:
    """Everything training and evaluation read, as lists of arrays."""

    items: list[Item]
    audio: list[NDArray]  # per item (frames, 44) float16 at the clip's own length
    noisy: dict[int, NDArray]  # test item index -> 10 dB SNR features
    words: list[list[Word]]  # per item, spread over the voiced span
    sentences: list[str]  # distinct texts, index for text features
    sentence_of: list[int]  # per item
    sent_emb: NDArray  # (S, 384) pooled sentence embeddings
    word_vecs: list[NDArray]  # per sentence (n_words, 384), last-layer word features
    motion: list[NDArray]  # per unit (frames, D) float16
    unit_ids: list[str]
    unit_types: list[str]
    unit_keywords: list[tuple[str, ...]]
    types: list[str]  # the library's types, sorted; index = class id
    type_keywords: list[tuple[str, ...]]  # per type
    desc_emb: NDArray  # (types, 384) embeddings of the type descriptions (baseline)

    @property
    def type_of(self) -> NDArray[np.int64]:
        """Per unit, the index of its type in ``types``."""
        index = {t: i for i, t in enumerate(self.types)}
        return np.array([index[t] for t in self.unit_types], dtype=np.int64)

    def label(self, item: int) -> int:
        """The item's class: its type's index, or ``len(types)`` for a neutral sentence."""
        t = self.items[item].type
        return self.types.index(t) if t != NULL else len(self.types)

    def units_of(self) -> dict[int, list[int]]:
        out: dict[int, list[int]] = {}
        for u, t in enumerate(self.type_of.tolist()):
            out.setdefault(t, []).append(u)
        return out


def build(workers: int = 2, out: Path = BUILD_DIR, limit: int | None = None) -> Path:
    """Synthesise, extract and cache; returns the cache folder. Re-running reuses audio already there.

    ``limit`` keeps that many items per split and type class (tests).
    """
    from gesticulate.library import load_library
    from gesticulate.library.speech import ESPEAK
    from gesticulate.library.texts import load_texts
    from gesticulate.text.encoder import TextEncoder

    texts = load_texts()
    items = make_items({k: t.sentences for k, t in texts.types.items()}, texts.neutral)
    if limit:
        kept: dict[tuple[str, str], int] = {}
        sel = []
        for it in items:
            key = (it.type, it.split)
            if kept.get(key, 0) < limit:
                kept[key] = kept.get(key, 0) + 1
                sel.append(it)
        items = sel
    AUDIO_DIR.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_job, [(it, ESPEAK) for it in items], chunksize=16))
    audio = [r[0] for r in results]
    noisy_idx = [i for i, r in enumerate(results) if r[1] is not None]
    lib = load_library()
    motion = [motion_features(lib.motion(u.id)).astype(np.float16) for u in lib.units]
    sentences = sorted({it.text for it in items})
    enc = TextEncoder()
    sent_emb = enc.embed(sentences)
    word_vecs = [enc.word_features(normalize_text(s)) if normalize_text(s) else np.zeros((0, 384), np.float32) for s in sentences]
    types = sorted(texts.types)
    desc_emb = enc.embed([texts.types[t].description for t in types])
    spans = np.array([active_span(a.astype(np.float32)) for a in audio], dtype=np.float32)
    np.savez(
        out / "data.npz",
        audio=np.concatenate(audio), audio_len=np.array([len(a) for a in audio]),
        noisy=np.concatenate([results[i][1] for i in noisy_idx]), noisy_idx=np.array(noisy_idx),
        motion=np.concatenate(motion), motion_len=np.array([len(m) for m in motion]),
        spans=spans, sent_emb=sent_emb, desc_emb=desc_emb,
        word_vecs=np.concatenate(word_vecs).astype(np.float16), word_len=np.array([len(w) for w in word_vecs]),
    )
    meta = {
        "items": [it.__dict__ for it in items],
        "sentences": sentences,
        "units": [{"id": u.id, "type": u.type, "keywords": list(u.keywords)} for u in lib.units],
        "types": [{"name": t, "keywords": list(texts.types[t].keywords)} for t in types],
        "train_voices": [v.__dict__ for v in TRAIN_VOICES], "test_voice": TEST_VOICE.__dict__,
    }
    (out / "meta.json").write_text(json.dumps(meta) + "\n")
    return out


def with_model_text(data: RetrievalData, model_dir: Path, cache: Path = BUILD_DIR) -> RetrievalData:
    """``data`` with its sentence and word features from the model's own tuned MiniLM (``inference.TEXT_DIR``), as
    the retriever computes them at run time; unchanged for a model that reads the shared MiniLM's features.
    Cached under ``cache`` per encoder file and set of sentences (both by checksum: a cache of the same encoder
    over an older data set would pair features with other sentences)."""
    from dataclasses import replace

    from gesticulate.retrieval.inference import TEXT_DIR, model_text_encoder
    from gesticulate.text.export import ONNX_NAME

    enc = model_text_encoder(model_dir)
    if enc is None:
        return data
    crc = zlib.crc32((model_dir / TEXT_DIR / ONNX_NAME).read_bytes())
    said = zlib.crc32("\n".join(data.sentences).encode())
    path = cache / f"text-{crc:08x}-{said:08x}.npz"
    if path.is_file():
        with np.load(path) as z:
            sent, flat, lens = z["sent_emb"], z["word_vecs"], z["word_len"]
    else:
        sent = enc.embed(data.sentences)
        vecs = [enc.word_features(normalize_text(s)) if normalize_text(s) else np.zeros((0, 384), np.float32)
                for s in data.sentences]
        flat, lens = np.concatenate(vecs).astype(np.float16), np.array([len(v) for v in vecs])
        cache.mkdir(parents=True, exist_ok=True)
        np.savez(path, sent_emb=sent, word_vecs=flat, word_len=lens)
    return replace(data, sent_emb=sent, word_vecs=[w.astype(np.float32) for w in _split(flat, lens)])


def _split(flat: NDArray, lengths: NDArray) -> list[NDArray]:
    return np.split(flat, np.cumsum(lengths)[:-1]) if len(lengths) else []


def load(folder: Path = BUILD_DIR) -> RetrievalData:
    meta = json.loads((folder / "meta.json").read_text())
    with np.load(folder / "data.npz") as z:
        arr = {k: z[k] for k in z.files}
    items = [Item(**d) for d in meta["items"]]
    sentences = meta["sentences"]
    index = {s: i for i, s in enumerate(sentences)}
    audio = _split(arr["audio"], arr["audio_len"])
    test_lens = arr["audio_len"][arr["noisy_idx"]]
    noisy = dict(zip(arr["noisy_idx"].tolist(), _split(arr["noisy"], test_lens), strict=True))
    words = [spread_words(it.text, (float(a), float(b))) for it, (a, b) in zip(items, arr["spans"], strict=True)]
    return RetrievalData(
        items=items, audio=audio, noisy=noisy, words=words, sentences=sentences,
        sentence_of=[index[it.text] for it in items], sent_emb=arr["sent_emb"],
        word_vecs=[w.astype(np.float32) for w in _split(arr["word_vecs"], arr["word_len"])],
        motion=_split(arr["motion"], arr["motion_len"]),
        unit_ids=[u["id"] for u in meta["units"]], unit_types=[u["type"] for u in meta["units"]],
        unit_keywords=[tuple(u["keywords"]) for u in meta["units"]],
        types=[t["name"] for t in meta["types"]], type_keywords=[tuple(t["keywords"]) for t in meta["types"]],
        desc_emb=arr["desc_emb"],
    )
