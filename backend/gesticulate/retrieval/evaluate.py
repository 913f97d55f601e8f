"""The retrieval tables on the held-out split (numpy + onnxruntime; no torch).

Queries are held-out sentences (never heard in training) spoken by the held-out voice.

Segment level, headline: **type top-1**, the top unit among all the library's units has the
query's type (mirror images and same-meaning gestures are one type, so the type is what a
gesture means). Baselines in the same run: random, keyword matching, MiniLM sentence against
type centroids, and the previous model (its types mapped by ``types.txt``).

Gesture / no gesture: a query is placed when its best unit beats the no-gesture point by the
margin; the margin is chosen for the best balanced accuracy on half the held-out sentences (by hash) and
precision / recall are reported on the other half, with neutral sentences as the negatives.
Wrong-type placements are counted separately.

Frame level, two protocols side by side: the paper's (speech frame i of the clip, the paired
unit's motion frames [i-25, i+50], a hit within +-5; 5000 samples) and "in context", where the
query is the clip between two other held-out clips, so the speech window does not show where
the clip begins or ends; only frames inside the clip are scored.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from gesticulate.retrieval.batches import MotionStats, pair_unit, sample
from gesticulate.retrieval.data import BUILD_DIR, NULL, RetrievalData, audio_path, load_speech, with_model_text
from gesticulate.retrieval.inference import (
    HEAD_NPZ,
    TEXT_DIR,
    KeywordIndex,
    Retriever,
    SpeechQueryEncoder,
    model_text_encoder,
)
from gesticulate.text.encoder import TextEncoder
from gesticulate.transcript.words import Word, normalize_word

FRAME_SAMPLES = 5000
ASR_FILE = "asr.json"
HUB_QUERIES = 1200  # training queries the hubness correction is measured on
HUB_K = 10


def _identity_stats(dim: int) -> MotionStats:
    return MotionStats(np.zeros(dim, np.float32), np.ones(dim, np.float32))


def encode_motion(onnx_path: Path, motions: list[NDArray]) -> tuple[list[NDArray], NDArray]:
    import onnxruntime as ort

    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    frames, segs = [], []
    for m in motions:
        f, s = sess.run(None, {"motion": m.astype(np.float32)[None]})
        frames.append(f[0])
        segs.append(s[0])
    return frames, np.stack(segs)


def load_null(model_dir: Path) -> NDArray[np.float32]:
    path = model_dir / "null.npy"
    if path.is_file():
        return np.load(path).astype(np.float32)
    with np.load(model_dir / "library_embeddings.npz") as z:
        return z["null"].astype(np.float32)


def load_type_points(model_dir: Path) -> NDArray[np.float32] | None:
    """The model's type points, or None for a model without them."""
    path = model_dir / "types.npy"
    if path.is_file():
        return np.load(path).astype(np.float32)
    npz = model_dir / "library_embeddings.npz"
    if npz.is_file():
        with np.load(npz) as z:
            if "types" in z.files:
                return z["types"].astype(np.float32)
    return None


def encode_queries(
    speech: SpeechQueryEncoder, data: RetrievalData, items: list[int], keywords: KeywordIndex, noisy: bool = False,
    transcripts: dict[int, list[Word]] | None = None, stretch: bool = False, text_enc: TextEncoder | None = None,
) -> tuple[list[NDArray], NDArray]:
    """Frame and segment embeddings of each query at its own length, or (``stretch``, frame level) stretched to
    the unit of its type nearest in length: that unit's length must not reach the segment level. ``transcripts``
    are encoded by ``text_enc`` (default: the shared MiniLM)."""
    stats = _identity_stats(data.motion[0].shape[1])
    if transcripts is not None and text_enc is None:
        from gesticulate.text.encoder import default_encoder

        text_enc = default_encoder()
    frames, segs = [], []
    for i in items:
        kw: dict = {}
        if noisy:
            kw["audio"] = data.noisy[i]
        if transcripts is not None and text_enc is not None:
            ws = transcripts[i]
            toks = [normalize_word(w.text) for w in ws]
            kw["words"] = ws
            kw["word_vecs"] = text_enc.word_features(toks) if toks else np.zeros((0, 384), np.float32)
            kw["sentence"] = text_enc.embed([" ".join(toks)])[0]
        unit = pair_unit(data, i, None) if stretch else -1
        a, t, s, hits, _, _ = sample(data, i, unit, stats, keywords, None, None, None, **kw)
        f, g = speech.encode(a, t, s, hits if keywords.n else None)
        frames.append(f)
        segs.append(g)
    return frames, np.stack(segs)


def hub_bias(speech: SpeechQueryEncoder, data: RetrievalData, m_seg: NDArray, keywords: KeywordIndex,
             seed: int = 0) -> NDArray[np.float32]:
    """Per unit, half its mean cosine to its ``HUB_K`` nearest training queries (CSLS, Lample et al. 2018).

    Subtracting it from the cosine pushes back hub units that lie close to most queries. Measured on
    training speech only, so the held-out split stays unseen.
    """
    train = [i for i, it in enumerate(data.items) if it.split == "train" and it.type != NULL]
    pick = sorted(np.random.default_rng(seed).choice(train, size=min(HUB_QUERIES, len(train)), replace=False).tolist())
    _, q = encode_queries(speech, data, pick, keywords)
    sims = m_seg @ q.T  # (units, queries)
    k = min(HUB_K, sims.shape[1])
    return (0.5 * np.sort(sims, axis=1)[:, -k:].mean(1)).astype(np.float32)


def frame_accuracy(q_frames: list[NDArray], m_frames: list[NDArray], units: list[int], rng: np.random.Generator,
                   random_scores: bool = False, offsets: list[int] | None = None) -> float:
    """The paper's frame test; ``offsets`` gives where each clip starts inside its query (context protocol)."""
    hits = 0
    for _ in range(FRAME_SAMPLES):
        k = int(rng.integers(len(q_frames)))
        m = m_frames[units[k]]
        off = offsets[k] if offsets is not None else 0
        q = q_frames[k][off : off + len(m)]
        n = min(len(q), len(m))
        i = int(rng.integers(n))
        lo, hi = max(0, i - 25), min(n, i + 51)
        scores = rng.random(hi - lo) if random_scores else m[lo:hi] @ q[i]
        hits += abs(lo + int(np.argmax(scores)) - i) <= 5
    return hits / FRAME_SAMPLES


def context_queries(speech: SpeechQueryEncoder, data: RetrievalData, items: list[int], keywords: KeywordIndex,
                    seed: int = 0) -> tuple[list[NDArray], list[int]]:
    """Each clip between two other held-out clips (their speech features and words joined), encoded as one window;
    returns the frame embeddings and where the clip starts in each."""
    from gesticulate.audio.features import normalize
    from gesticulate.constants import FPS
    from gesticulate.retrieval.data import resample_time
    from gesticulate.text.frames import frame_word_vectors

    rng = np.random.default_rng(seed)
    out, offsets = [], []
    for i in items:
        before, after = (int(x) for x in rng.choice(items, size=2))
        u = pair_unit(data, i, None)
        mid = resample_time(data.audio[i].astype(np.float32), len(data.motion[u]))
        parts = [data.audio[before].astype(np.float32), mid, data.audio[after].astype(np.float32)]
        scale = len(mid) / len(data.audio[i])
        starts = np.cumsum([0] + [len(p) for p in parts[:-1]])
        ws: list[Word] = []
        vecs = []
        for k, (j, sc) in enumerate(((before, 1.0), (i, scale), (after, 1.0))):
            t0 = starts[k] / FPS
            ws += [Word(w.text, t0 + w.start * sc, t0 + w.end * sc) for w in data.words[j]]
            vecs.append(data.word_vecs[data.sentence_of[j]])
        audio = np.concatenate(parts)
        v = np.concatenate(vecs)
        text = frame_word_vectors(ws, v, len(audio), FPS) if len(v) else np.zeros((len(audio), 384), np.float32)
        sent = data.sent_emb[data.sentence_of[i]]
        f, _ = speech.encode(normalize(audio), text, sent, keywords.hits([w.text for w in ws]) if keywords.n else None)
        out.append(f)
        offsets.append(int(starts[1]))
    return out, offsets


def type_top1(unit_scores: NDArray, labels: list[int], unit_type: NDArray, rng: np.random.Generator) -> dict[str, float]:
    """unit_scores (queries, units): the top unit's type against the query's; ties broken at random."""
    s = unit_scores + rng.random(unit_scores.shape) * 1e-6
    order = np.argsort(-s, axis=1)[:, :5]
    top = unit_type[order]
    lab = np.array(labels)
    return {"type_top1": float((top[:, 0] == lab).mean()), "type_top5": float((top == lab[:, None]).any(1).mean())}


def gesture_decision(margin_scores: NDArray, best_type: NDArray, labels: list[int], n_types: int,
                     fit: NDArray) -> dict[str, object]:
    """Gesture / no gesture from ``margin_scores`` (best unit less the no-gesture score): the margin with the
    best balanced accuracy (the mean of the gesture and the neutral sentences' hit rates) on the ``fit`` queries,
    precision, recall and wrong-type share on the others.

    Why not the best F1: 92 % of the held-out sentences deserve a gesture, so F1 rewards placing nearly
    everything (for the grown-texts model of models/retrieval/README.md its margin put a gesture on about a
    third of the neutral sentences); balanced accuracy weighs the two kinds alike, whatever their counts.
    """
    lab = np.array(labels)
    pos = lab < n_types
    neg = ~pos
    best, margin = -1.0, 0.0
    for m in np.unique(margin_scores[fit]):
        placed = margin_scores >= m
        hit = (placed & pos & fit).sum() / max((pos & fit).sum(), 1)
        refused = (~placed & neg & fit).sum() / max((neg & fit).sum(), 1)
        if (balanced := (hit + refused) / 2) > best:
            best, margin = float(balanced), float(m)
    p, r, wrong = decision_at(margin, margin_scores, best_type, labels, n_types, ~fit)
    return {"margin": margin, "precision": p, "recall": r, "wrong_type_share": wrong,
            "criterion": "best balanced accuracy (gesture sentences against neutral ones, weighed alike) on held-out "
                         "sentences of even hash; precision / recall on the odd ones"}


def decision_at(margin: float, margin_scores: NDArray, best_type: NDArray, labels: list[int], n_types: int,
                sel: NDArray) -> tuple[float, float, float]:
    """Precision, recall and wrong-type share of placing the ``sel`` queries whose score reaches ``margin``."""
    lab = np.array(labels)
    pos = lab < n_types
    placed = (margin_scores >= margin) & sel
    tp = (placed & pos).sum()
    wrong = (placed & pos & (best_type != lab)).sum() / max(placed.sum(), 1)
    return float(tp / max(placed.sum(), 1)), float(tp / max((pos & sel).sum(), 1)), float(wrong)


def window_decision(model_dir: Path, data: RetrievalData, transcripts: dict[int, list[Word]] | None = None
                    ) -> dict[str, object]:
    """Gesture / no gesture as placement decides it: a held-out sentence gets a gesture when any of the run
    time's windows over it (3, 5 and 7 words at every word, ``Retriever.candidates``) beats no gesture by the
    margin. Its margin (best balanced accuracy on the even-hash half, figures on the odd half) is the one
    ``threshold.json`` keeps: a margin chosen on whole-sentence embeddings let 2 of 3 neutral sentences place a
    unit somewhere in their windows. ``transcripts``: the same at that margin on recognised words."""
    retriever = Retriever(model_dir=model_dir, margin=float("-inf"))
    n_types = len(data.types)
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    labels = [data.label(i) for i in test]
    scores, kinds = placement_scores(retriever, data, test)
    out: dict[str, object] = gesture_decision(scores, kinds, labels, n_types, fit_half(data, test))
    margin = cast(float, out["margin"])
    out["criterion"] = f"placement's windows over each held-out sentence; {out['criterion']}"
    lab = np.array(labels)
    out["neutral_placed"] = float((scores[lab == n_types] >= margin).mean())
    if transcripts:
        sub = [i for i in test if i in transcripts]
        s_scores, s_kinds = placement_scores(retriever, data, sub, transcripts)
        p, r, wrong = decision_at(margin, s_scores, s_kinds, [data.label(i) for i in sub], n_types,
                                  np.ones(len(sub), bool))
        out["recognised"] = {"n": len(sub), "precision": p, "recall": r, "wrong_type_share": wrong}
    return out


def placement_scores(retriever: Retriever, data: RetrievalData, items: list[int],
                     words: dict[int, list[Word]] | None = None) -> tuple[NDArray, NDArray]:
    """Per item, the best score over no gesture among the run time's candidates (-inf where none) and its type's
    index (-1); ``words``: transcripts instead of the items' own words. ``retriever`` should keep every window
    (a margin of -inf) so that any margin can be applied afterwards."""
    scores, kinds = np.full(len(items), -np.inf), np.full(len(items), -1)
    for k, i in enumerate(items):
        said = [w for w in (data.words[i] if words is None else words[i]) if normalize_word(w.text)]
        found = retriever.candidates(said, data.audio[i].astype(np.float32)) if said else []
        if found:
            top = max(found, key=lambda p: p.score)
            scores[k], kinds[k] = top.score, data.types.index(top.type)
    return scores, kinds


def fit_half(data: RetrievalData, items: list[int]) -> NDArray[np.bool_]:
    return np.array([zlib.crc32(data.items[i].text.encode()) % 2 == 0 for i in items])


def load_transcripts(data: RetrievalData, folder: Path = BUILD_DIR) -> dict[int, list[Word]]:
    """The cached transcripts of ``data``'s items, by item index. The cache is keyed by each clip's audio file (its
    text, voice, pitch and rate), not by the index, so a rebuilt data set with more sentences does not pair a
    transcript with another sentence."""
    path = folder / ASR_FILE
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    heard = {k: [Word(*w) for w in v] for k, v in doc["words"].items()}
    return {i: heard[audio_path(it).name] for i, it in enumerate(data.items) if audio_path(it).name in heard}


def transcribe(data: RetrievalData, n: int, folder: Path = BUILD_DIR, seed: int = 0) -> dict[int, list[Word]]:
    """Transcripts of ``n`` held-out queries by the pipeline's recogniser (cached; the engine is recorded)."""
    from gesticulate.transcript.engines import AsrConfig, load_recognizer

    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    pick = sorted(np.random.default_rng(seed).choice(test, size=min(n, len(test)), replace=False).tolist())
    done = load_transcripts(data, folder)
    rec = load_recognizer(AsrConfig.from_env(threads=1))
    for i in pick:
        if i not in done:
            done[i] = rec.recognize(load_speech(audio_path(data.items[i])), 16000)
    save_transcripts(data, done, type(rec).__name__, folder)
    return done


def save_transcripts(data: RetrievalData, heard: dict[int, list[Word]], engine: str, folder: Path = BUILD_DIR) -> None:
    """The cache ``load_transcripts`` reads: each item's words under its audio file's name, and the engine."""
    words = {audio_path(data.items[k]).name: [[w.text, w.start, w.end] for w in v] for k, v in heard.items()}
    (folder / ASR_FILE).write_text(json.dumps({"engine": engine, "words": words}))


def asr_engine(folder: Path = BUILD_DIR) -> str:
    path = folder / ASR_FILE
    return str(json.loads(path.read_text()).get("engine", "")) if path.is_file() else ""


def evaluate_model(model_dir: Path, data: RetrievalData, seed: int = 0, robustness: bool = False,
                   transcripts: dict[int, list[Word]] | None = None) -> dict[str, object]:
    from gesticulate.retrieval.config import RetrievalConfig

    cfg = RetrievalConfig.load(model_dir / "config.json")
    data = with_model_text(data, model_dir)
    text_enc = model_text_encoder(model_dir)
    keywords = KeywordIndex(data.type_keywords if cfg.model.n_keywords else [])
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    typed = [i for i in test if data.items[i].type != NULL]
    labels = [data.label(i) for i in test]
    speech = SpeechQueryEncoder(model_dir / "speech_encoder.onnx")
    m_frames, m_seg = encode_motion(model_dir / "motion_encoder.onnx", data.motion)
    null = load_null(model_dir)
    hub = hub_bias(speech, data, m_seg, keywords)
    _, q_seg = encode_queries(speech, data, test, keywords)
    unit_type = data.type_of
    n_types = len(data.types)
    is_typed = np.array([lab < n_types for lab in labels])

    points = load_type_points(model_dir)

    def unit_scores(q: NDArray) -> NDArray:
        """What Retriever ranks by: the unit's hubness-corrected cosine plus its type point's cosine."""
        s = q @ m_seg.T - hub
        return s if points is None else s + (q @ points.T)[:, unit_type]

    def tables(q: NDArray, sel: NDArray, lab: list[int], fit: NDArray) -> dict[str, object]:
        scores = unit_scores(q)
        t = type_top1(scores[sel], [x for x, s in zip(lab, sel, strict=True) if s], unit_type, np.random.default_rng(seed + 1))
        best_type = unit_type[scores.argmax(1)]
        return {**t, "gesture": gesture_decision(scores.max(1) - q @ null, best_type, lab, n_types, fit)}

    fit = fit_half(data, test)
    out: dict[str, object] = tables(q_seg, is_typed, labels, fit)
    out["no_hub_correction"] = type_top1((unit_scores(q_seg) + hub)[is_typed], [x for x in labels if x < n_types], unit_type,
                                         np.random.default_rng(seed + 1))
    out["unit_cosine_only"] = type_top1((q_seg @ m_seg.T - hub)[is_typed], [x for x in labels if x < n_types], unit_type,
                                        np.random.default_rng(seed + 1))
    kw_hits = np.stack([KeywordIndex(data.type_keywords).hits([w.text for w in data.words[i]]) for i in test])
    gated = unit_scores(q_seg) + 1e3 * (kw_hits[:, unit_type] > 0)
    out["keyword_gated"] = type_top1(gated[is_typed], [x for x in labels if x < n_types], unit_type,
                                     np.random.default_rng(seed + 1))
    head = model_dir / TEXT_DIR / HEAD_NPZ
    if head.is_file():  # the tuned MiniLM's own classifier on the sentence embedding: the text alone, no towers
        with np.load(head) as z:
            logits = data.sent_emb[[data.sentence_of[i] for i in test]] @ z["weight"].T + z["bias"]
        out["text_classifier"] = type_scores_table(logits[:, :n_types], labels, n_types, np.random.default_rng(seed + 1),
                                                   fit, logits[:, n_types])
    typed_units = [pair_unit(data, i, None) for i in typed]
    typed_frames, _ = encode_queries(speech, data, typed, keywords, stretch=True)
    out["frame"] = frame_accuracy(typed_frames, m_frames, typed_units, np.random.default_rng(seed))
    cf, offs = context_queries(speech, data, typed, keywords, seed)
    out["frame_in_context"] = frame_accuracy(cf, m_frames, typed_units, np.random.default_rng(seed), offsets=offs)
    if robustness:
        _, ns = encode_queries(speech, data, test, keywords, noisy=True)
        out["noise_10db"] = tables(ns, is_typed, labels, fit)
        if transcripts:
            sub = [i for i in test if i in transcripts]
            sl = [data.label(i) for i in sub]
            ssel = np.array([x < n_types for x in sl])
            _, asg = encode_queries(speech, data, sub, keywords, transcripts=transcripts, text_enc=text_enc)
            _, csg = encode_queries(speech, data, sub, keywords)
            # The true words through the transcript path (lower case, no punctuation, as Retriever embeds them).
            _, nsg = encode_queries(speech, data, sub, keywords, transcripts={i: data.words[i] for i in sub},
                                    text_enc=text_enc)
            sfit = fit_half(data, sub)
            out["asr_subset"] = {"n": len(sub), "engine": asr_engine(), "asr": tables(asg, ssel, sl, sfit),
                                 "true_text": tables(csg, ssel, sl, sfit), "true_words": tables(nsg, ssel, sl, sfit)}
    return out


def keyword_type_scores(data: RetrievalData, items: list[int], transcripts: dict[int, list[Word]] | None = None) -> NDArray:
    """Keyword matching: per type, whether one of its keywords is said (ties broken at random by the caller)."""
    index = KeywordIndex(data.type_keywords)
    said = [[w.text for w in (transcripts[i] if transcripts is not None else data.words[i])] for i in items]
    return np.stack([index.hits(s) for s in said])


def type_scores_table(scores: NDArray, labels: list[int], n_types: int, rng: np.random.Generator,
                      fit: NDArray, null_scores: NDArray | None = None) -> dict[str, object]:
    """Type top-1 of a per-type scorer on the gesture queries, and its gesture decision (a type scores above the
    null score, or above 0 where there is none) with the same margin rule as ours."""
    lab = np.array(labels)
    s = scores + rng.random(scores.shape) * 1e-6
    typed = lab < n_types
    best = s.argmax(1)
    out: dict[str, object] = {"type_top1": float((best[typed] == lab[typed]).mean()),
                              "type_top5": float((np.argsort(-s, 1)[:, :5] == lab[:, None]).any(1)[typed].mean())}
    margin = s.max(1) - (null_scores if null_scores is not None else 0.0)
    out["gesture"] = gesture_decision(margin, best, labels, n_types, fit)
    return out


def baselines(data: RetrievalData, seed: int = 0, old_model: Path | None = None) -> dict[str, object]:
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    labels = [data.label(i) for i in test]
    n = len(data.types)
    fit = fit_half(data, test)
    typed = [i for i, lab in zip(test, labels, strict=True) if lab < n]
    units = [pair_unit(data, i, None) for i in typed]
    rng = np.random.default_rng(seed)
    fake = [np.zeros((len(data.motion[u]), 1)) for u in units]
    out: dict[str, object] = {
        "random": {"frame": frame_accuracy(fake, [np.zeros((len(m), 1)) for m in data.motion], units, rng, random_scores=True),
                   **type_scores_table(np.zeros((len(test), n)), labels, n, np.random.default_rng(seed + 1), fit,
                                       np.random.default_rng(seed + 2).random(len(test)))},
        "keyword": type_scores_table(keyword_type_scores(data, test), labels, n, np.random.default_rng(seed + 1), fit),
    }
    q = data.sent_emb[[data.sentence_of[i] for i in test]]
    cent, null_c = type_centroids(data)
    out["minilm_type_centroid"] = type_scores_table(q @ cent.T, labels, n, np.random.default_rng(seed + 1), fit, q @ null_c)
    out["minilm_description"] = type_scores_table(q @ data.desc_emb.T, labels, n, np.random.default_rng(seed + 1), fit)
    if old_model is not None and (old_model / "speech_encoder.onnx").is_file():
        out["old_model"] = old_model_scores(old_model, data, test, labels, fit, seed)
    return out


def type_centroids(data: RetrievalData) -> tuple[NDArray, NDArray]:
    """(types, 384) normalised mean MiniLM embedding of each type's training sentences, and that of the neutral ones."""
    acc = np.zeros((len(data.types) + 1, data.sent_emb.shape[1]))
    for i, it in enumerate(data.items):
        if it.split == "train":
            acc[data.label(i)] += data.sent_emb[data.sentence_of[i]]
    acc /= np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-9)
    return acc[:-1], acc[-1]


def old_model_scores(folder: Path, data: RetrievalData, test: list[int], labels: list[int], fit: NDArray,
                     seed: int) -> dict[str, object]:
    """The previous retriever (issue #4: 86 types, no null class) on these queries: its top unit's type, mapped to
    today's types by types.txt; its keyword-free threshold decides gesture / no gesture."""
    from gesticulate.library.texts import load_texts

    texts = load_texts()
    old_units = json.loads((folder / "library_units.json").read_text())
    old_types = np.array([data.types.index(texts.meaning_of(u["type"])) for u in old_units])
    with np.load(folder / "library_embeddings.npz") as z:
        seg, hub = z["segment"].astype(np.float32), z["hub"].astype(np.float32)
    threshold = float(json.loads((folder / "threshold.json").read_text())["threshold"])
    speech = SpeechQueryEncoder(folder / "speech_encoder.onnx")
    _, q = encode_queries(speech, data, test, KeywordIndex([]))
    scores = q @ seg.T - hub
    per_type = np.full((len(test), len(data.types)), -np.inf)
    for t in np.unique(old_types):
        per_type[:, t] = scores[:, old_types == t].max(1)
    return type_scores_table(per_type, labels, len(data.types), np.random.default_rng(seed + 1), fit,
                             np.full(len(test), threshold))
