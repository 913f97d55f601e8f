"""The retrieval data set: library units paired with espeak-ng speech of their example sentences.

Held-out split, both ways at once: per gesture type about a quarter of its distinct example
sentences are test sentences (never spoken in training, by any unit), and test speech uses a
voice that no training sample uses. Training speech: every training sentence of every unit in
two of the three training voices (pitch jittered), so each unit is heard in >= 3 voice/pitch
variants. Audio is cached under ``build/retrieval-audio/``, features under ``build/retrieval/``.

Word times inside the synthetic speech are not known; the words are spread over the voiced
span in proportion to their length in letters (espeak speaks at an even rate), which is what
frame-aligned text features need. At run time the transcript's real word times are used.
"""

from __future__ import annotations

import json
import subprocess
import wave
import zlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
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
LIB_AUDIO_DIR = REPO_ROOT / "build" / "library-audio"
TRAIN_VOICES = VOICES[:3]
TEST_VOICE = VOICES[3]
TEST_FRACTION = 0.25
NOISE_SNR_DB = 10.0


@dataclass(frozen=True)
class Item:
    unit: int  # index into the library's units
    sentence: int  # index into the unit's sentences
    text: str
    voice: str
    pitch: int
    rate: int
    gap: int
    split: str  # "train" or "test"


def _stable(text: str) -> int:
    return zlib.crc32(text.encode())


def split_sentences(units: list) -> set[str]:
    """The held-out sentence texts: per type, the ceil(25 %) of its distinct sentences ranked first by a stable hash."""
    by_type: dict[str, set[str]] = {}
    for u in units:
        by_type.setdefault(u.type, set()).update(u.sentences)
    held: set[str] = set()
    for texts in by_type.values():
        ranked = sorted(texts, key=lambda t: (_stable(t), t))
        k = max(1, int(np.ceil(TEST_FRACTION * len(ranked)))) if len(ranked) > 1 else 0
        held.update(ranked[:k])
    return held


def make_items(units: list) -> list[Item]:
    held = split_sentences(units)
    items: list[Item] = []
    for ui, u in enumerate(units):
        speech = {s.sentence: s for s in u.speech}
        for k, text in enumerate(u.sentences):
            s = speech[k]
            if text in held:
                items.append(Item(ui, k, text, TEST_VOICE.name, TEST_VOICE.pitch, s.rate, s.gap, "test"))
                continue
            # Two training voices per sentence, rotating; pitch jittered by a stable per-sample offset.
            first = (ui + k) % len(TRAIN_VOICES)
            for v in (TRAIN_VOICES[first], TRAIN_VOICES[(first + 1) % len(TRAIN_VOICES)]):
                jitter = (_stable(f"{u.id}/{k}/{v.name}") % 21) - 10
                items.append(Item(ui, k, text, v.name, v.pitch + jitter, s.rate, s.gap, "train"))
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
    """Linear resampling of (T, C) along time to n frames (espeak's length is within ~5 % of the motion's)."""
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


def audio_path(unit_id: str, it: Item) -> Path:
    return AUDIO_DIR / f"{unit_id}_{it.sentence}_{it.voice.replace('+', '-')}_{it.pitch}.wav"


def _job(args: tuple[str, Item, int, str]) -> tuple[NDArray, NDArray | None]:
    from gesticulate.audio.features import audio_features

    unit_id, it, frames, espeak = args
    lib = LIB_AUDIO_DIR / f"{unit_id}_{it.sentence}.wav"
    orig = VOICES[it.sentence % len(VOICES)]
    if lib.is_file() and orig.name == it.voice and orig.pitch == it.pitch:
        path = lib  # the library's own synthesis is exactly this sample
    else:
        path = audio_path(unit_id, it)
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            cmd = [espeak, "-v", it.voice, "-p", str(it.pitch), "-s", str(it.rate), "-g", str(it.gap), "-w", str(path), it.text]
            subprocess.run(cmd, check=True, capture_output=True)
    y = load_speech(path)
    clean = resample_time(audio_features(y), frames).astype(np.float16)
    noisy = None
    if it.split == "test":
        noisy = resample_time(audio_features(add_noise(y, NOISE_SNR_DB, _stable(str(path)))), frames).astype(np.float16)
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
    """Everything training and evaluation read, as flat arrays with offsets."""

    items: list[Item]
    audio: list[NDArray]  # per item (frames, 44) float16, at the unit's motion length
    noisy: dict[int, NDArray]  # test item index -> 10 dB SNR features
    motion: list[NDArray]  # per unit (frames, D) float32
    words: list[list[Word]]  # per item, spread over the voiced span
    sentences: list[str]  # distinct texts, index for text features
    sentence_of: list[int]  # per item
    sent_emb: NDArray  # (S, 384) pooled sentence embeddings
    word_vecs: list[NDArray]  # per sentence (n_words, 384), last-layer word features
    desc_emb: NDArray  # (units, 384) description embeddings (baseline)
    unit_ids: list[str]
    unit_types: list[str]
    unit_keywords: list[tuple[str, ...]]
    alt_texts: list[tuple[str, ...]] = field(default_factory=list)  # per unit: its library texts (``unit_texts``)
    alt_emb: list[NDArray] = field(default_factory=list)  # per unit (texts, 384) sentence embeddings of those
    alt_vecs: list[list[NDArray]] = field(default_factory=list)  # per unit, per text (words, 384) word features

    @property
    def type_of(self) -> NDArray[np.int64]:
        """Per unit, the index of its type among the sorted type names."""
        names = sorted(set(self.unit_types))
        index = {t: i for i, t in enumerate(names)}
        return np.array([index[t] for t in self.unit_types], dtype=np.int64)


def unit_texts(description: str, keywords: tuple[str, ...]) -> tuple[str, ...]:
    """The library's own words for a unit, used as extra training text: the description, its gloss (what follows
    the colon, without the provenance in brackets) and the keywords. About three example sentences per type are
    too few for the speech tower to learn what a type means; these add the library's wording of the same meaning."""
    head = description.split("(")[0].strip()
    gloss = head.split(":", 1)[1].strip() if ":" in head else head
    return description, gloss, " ".join(keywords)


def build(workers: int = 2, out: Path = BUILD_DIR, limit: int | None = None) -> Path:
    """Synthesise, extract and cache; returns the cache folder. Re-running reuses audio already there.

    ``limit`` keeps the first units only (tests); the split is decided on the whole library either way.
    """
    from gesticulate.library import load_library
    from gesticulate.library.speech import ESPEAK
    from gesticulate.text.encoder import TextEncoder

    lib = load_library()
    items = make_items(lib.units)
    units = lib.units[:limit] if limit else lib.units
    items = [it for it in items if it.unit < len(units)]
    AUDIO_DIR.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(units[it.unit].id, it, units[it.unit].frames, ESPEAK) for it in items]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_job, jobs, chunksize=16))
    audio = [r[0] for r in results]
    noisy_idx = [i for i, r in enumerate(results) if r[1] is not None]
    motion = [motion_features(lib.motion(u.id)).astype(np.float16) for u in units]
    sentences = sorted({it.text for it in items})
    enc = TextEncoder()
    sent_emb = enc.embed(sentences)
    word_vecs = [enc.word_features(normalize_text(s)) if normalize_text(s) else np.zeros((0, 384), np.float32) for s in sentences]
    desc_emb = enc.embed([u.description for u in units])
    spans = np.array([active_span(a.astype(np.float32)) for a in audio], dtype=np.float32)
    np.savez(
        out / "data.npz",
        audio=np.concatenate(audio), audio_len=np.array([len(a) for a in audio]),
        noisy=np.concatenate([results[i][1] for i in noisy_idx]), noisy_idx=np.array(noisy_idx),
        motion=np.concatenate(motion), motion_len=np.array([len(m) for m in motion]),
        spans=spans, sent_emb=sent_emb, desc_emb=desc_emb,
        word_vecs=np.concatenate(word_vecs), word_len=np.array([len(w) for w in word_vecs]),
    )
    meta = {
        "items": [it.__dict__ for it in items],
        "sentences": sentences,
        "units": [{"id": u.id, "type": u.type, "keywords": list(u.keywords)} for u in units],
        "train_voices": [v.__dict__ for v in TRAIN_VOICES], "test_voice": TEST_VOICE.__dict__,
    }
    (out / "meta.json").write_text(json.dumps(meta) + "\n")
    return out


ALT_FILE = "alt_text.npz"


def _alt_text(folder: Path, unit_ids: list[str]) -> tuple[list[tuple[str, ...]], list[NDArray], list[list[NDArray]]]:
    """Embeddings of every unit's ``unit_texts``, cached beside the data (rebuilt when the texts change)."""
    from gesticulate.library import load_library

    lib = load_library()
    texts = [unit_texts(u.description, tuple(u.keywords)) for u in (lib.get(uid) for uid in unit_ids)]
    flat = [t for ts in texts for t in ts]
    path = folder / ALT_FILE
    cached = None
    if path.is_file():
        with np.load(path) as z:
            if z["texts"].tolist() == flat:
                cached = (z["emb"], z["vecs"], z["vec_len"])
    if cached is None:
        from gesticulate.text.encoder import TextEncoder

        enc = TextEncoder()
        vecs = [enc.word_features(normalize_text(t)) if normalize_text(t) else np.zeros((0, 384), np.float32) for t in flat]
        cached = (enc.embed(flat), np.concatenate(vecs).astype(np.float16), np.array([len(v) for v in vecs]))
        np.savez(path, texts=np.array(flat), emb=cached[0], vecs=cached[1], vec_len=cached[2])
    emb, vecs, lens = cached
    per = _split(vecs.astype(np.float32), lens)
    k = len(texts[0]) if texts else 0
    return texts, [emb[i * k : (i + 1) * k] for i in range(len(texts))], [per[i * k : (i + 1) * k] for i in range(len(texts))]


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
    unit_ids = [u["id"] for u in meta["units"]]
    alt_texts, alt_emb, alt_vecs = _alt_text(folder, unit_ids)
    return RetrievalData(
        items=items, audio=audio, noisy=noisy, motion=_split(arr["motion"], arr["motion_len"]), words=words,
        sentences=sentences, sentence_of=[index[it.text] for it in items], sent_emb=arr["sent_emb"],
        word_vecs=_split(arr["word_vecs"], arr["word_len"]), desc_emb=arr["desc_emb"],
        unit_ids=unit_ids, unit_types=[u["type"] for u in meta["units"]],
        unit_keywords=[tuple(u["keywords"]) for u in meta["units"]], alt_texts=alt_texts, alt_emb=alt_emb, alt_vecs=alt_vecs,
    )


if __name__ == "__main__":
    import sys
    import time

    t0 = time.time()
    print(build(workers=int(sys.argv[1]) if len(sys.argv) > 1 else 2), f"{time.time() - t0:.0f} s")
