"""The paper's retrieval tables on the held-out split (numpy + onnxruntime; no torch).

Frame level (Table 1, left): for a speech frame i of a held-out query, search the true
unit's motion frames in [i-25, i+50]; a hit when the most similar lies within [i-5, i+5];
5000 samples. Segment level: the true unit's motion among all units of the library, by
segment cosine; top-1 over 1000 trials (type-level top-1 and unit top-5 reported beside it,
since units of one type share example sentences). Queries are held-out sentences spoken by
the held-out voice. Robustness: the same queries with white noise at 10 dB SNR, and with
pocketsphinx transcripts instead of the true text (on the subset transcribed).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.retrieval.batches import MotionStats, sample
from gesticulate.retrieval.data import BUILD_DIR, RetrievalData, load_speech
from gesticulate.retrieval.inference import SpeechQueryEncoder, _stem
from gesticulate.transcript.words import Word, normalize_text, normalize_word

FRAME_SAMPLES = 5000
SEGMENT_TRIALS = 1000
ASR_FILE = "asr.json"
HUB_QUERIES = 1200  # training queries the hubness correction is measured on
HUB_K = 10


def _identity_stats(dim: int) -> MotionStats:
    return MotionStats(np.zeros(dim, np.float32), np.ones(dim, np.float32))


def encode_motion(onnx_path: Path, data: RetrievalData) -> tuple[list[NDArray], NDArray]:
    import onnxruntime as ort

    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    frames, segs = [], []
    for m in data.motion:
        f, s = sess.run(None, {"motion": m.astype(np.float32)[None]})
        frames.append(f[0])
        segs.append(s[0])
    return frames, np.stack(segs)


def encode_queries(
    speech: SpeechQueryEncoder, data: RetrievalData, items: list[int], noisy: bool = False,
    transcripts: dict[int, list[Word]] | None = None,
) -> tuple[list[NDArray], NDArray]:
    stats = _identity_stats(data.motion[0].shape[1])
    text_enc = None
    if transcripts is not None:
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
        a, t, s, _ = sample(data, i, stats, None, None, None, **kw)
        f, g = speech.encode(a, t, s)
        frames.append(f)
        segs.append(g)
    return frames, np.stack(segs)


def hub_bias(speech: SpeechQueryEncoder, data: RetrievalData, m_seg: NDArray, seed: int = 0) -> NDArray[np.float32]:
    """Per unit, half its mean cosine to its ``HUB_K`` nearest training queries (CSLS, Lample et al. 2018).

    A few units lie close to most queries (hubs) and win for all of them; subtracting this from the cosine
    (``cos - hub``, which ranks units as CSLS's ``2 cos - r_q - r_u`` does for one query) pushes hubs back.
    Measured on training speech only, so the held-out split stays unseen.
    """
    train = [i for i, it in enumerate(data.items) if it.split == "train"]
    pick = sorted(np.random.default_rng(seed).choice(train, size=min(HUB_QUERIES, len(train)), replace=False).tolist())
    _, q = encode_queries(speech, data, pick)
    sims = m_seg @ q.T  # (units, queries)
    k = min(HUB_K, sims.shape[1])
    return (0.5 * np.sort(sims, axis=1)[:, -k:].mean(1)).astype(np.float32)


def frame_accuracy(q_frames: list[NDArray], m_frames: list[NDArray], units: list[int], rng: np.random.Generator,
                   random_scores: bool = False) -> float:
    hits = 0
    for _ in range(FRAME_SAMPLES):
        k = int(rng.integers(len(q_frames)))
        q, m = q_frames[k], m_frames[units[k]]
        n = min(len(q), len(m))
        i = int(rng.integers(n))
        lo, hi = max(0, i - 25), min(n, i + 51)
        scores = rng.random(hi - lo) if random_scores else m[lo:hi] @ q[i]
        hits += abs(lo + int(np.argmax(scores)) - i) <= 5
    return hits / FRAME_SAMPLES


def segment_scores(scores: NDArray, units: list[int], types: list[str], rng: np.random.Generator) -> dict[str, float]:
    """scores (queries, units); ties broken at random (keyword matching ties a lot)."""
    top1 = type1 = top5 = 0
    for _ in range(SEGMENT_TRIALS):
        k = int(rng.integers(len(units)))
        s = scores[k] + rng.random(scores.shape[1]) * 1e-6
        order = np.argsort(-s)
        top1 += order[0] == units[k]
        type1 += types[order[0]] == types[units[k]]
        top5 += units[k] in order[:5]
    return {"top1": top1 / SEGMENT_TRIALS, "type_top1": type1 / SEGMENT_TRIALS, "top5": top5 / SEGMENT_TRIALS}


def keyword_scores(data: RetrievalData, items: list[int], transcripts: dict[int, list[Word]] | None = None) -> NDArray:
    """Hard-coded keyword matching: how many of a unit's keywords (stemmed) the query's words contain."""
    kws = [{_stem(k) for k in ks} for ks in data.unit_keywords]
    out = np.zeros((len(items), len(kws)))
    for r, i in enumerate(items):
        words = [w.text for w in transcripts[i]] if transcripts is not None else normalize_text(data.items[i].text)
        stems = {_stem(w) for w in words}
        out[r] = [len(stems & k) for k in kws]
    return out


def choose_threshold(best: NDArray, correct: NDArray) -> tuple[float, float, float]:
    """The threshold with the best F1 of 'retrieved unit has the right type' over these queries; (t, P, R)."""
    best_f1, best_t = -1.0, 0.0
    for t in np.unique(best):
        keep = best >= t
        p = correct[keep].mean() if keep.any() else 0.0
        r = (correct & keep).sum() / len(correct)
        f1 = 2 * p * r / max(p + r, 1e-9)
        if f1 > best_f1:
            best_f1, best_t = f1, float(t)
    return best_t, *precision_recall(best, correct, best_t)


def precision_recall(best: NDArray, correct: NDArray, t: float) -> tuple[float, float]:
    keep = best >= t
    p = float(correct[keep].mean()) if keep.any() else 0.0
    return p, float((correct & keep).sum() / len(correct))


def load_transcripts(folder: Path = BUILD_DIR) -> dict[int, list[Word]]:
    path = folder / ASR_FILE
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    return {int(k): [Word(*w) for w in v] for k, v in doc.items()}


def transcribe(data: RetrievalData, n: int, folder: Path = BUILD_DIR, seed: int = 0) -> dict[int, list[Word]]:
    """pocketsphinx transcripts of ``n`` held-out queries (one decoder, reused: ~1 s of CPU per second of speech)."""
    from gesticulate.retrieval.data import LIB_AUDIO_DIR, audio_path
    from gesticulate.transcript.recognize import decode_utterance, make_decoder, to_pcm16

    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    pick = sorted(np.random.default_rng(seed).choice(test, size=min(n, len(test)), replace=False).tolist())
    done = load_transcripts(folder)
    dec = make_decoder()
    for i in pick:
        if i in done:
            continue
        it = data.items[i]
        uid = data.unit_ids[it.unit]
        path = audio_path(uid, it)
        if not path.is_file():
            path = LIB_AUDIO_DIR / f"{uid}_{it.sentence}.wav"
        done[i] = decode_utterance(dec, to_pcm16(load_speech(path)))
        (folder / ASR_FILE).write_text(json.dumps({str(k): [[w.text, w.start, w.end] for w in v] for k, v in done.items()}))
    return done


def evaluate_model(model_dir: Path, data: RetrievalData, seed: int = 0, robustness: bool = False,
                   transcripts: dict[int, list[Word]] | None = None) -> dict[str, object]:
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    units = [data.items[i].unit for i in test]
    speech = SpeechQueryEncoder(model_dir / "speech_encoder.onnx")
    m_frames, m_seg = encode_motion(model_dir / "motion_encoder.onnx", data)
    hub = hub_bias(speech, data, m_seg)
    q_frames, q_seg = encode_queries(speech, data, test)
    rng = np.random.default_rng(seed)
    scores = q_seg @ m_seg.T - hub  # what Retriever ranks by
    out: dict[str, object] = {
        "frame": frame_accuracy(q_frames, m_frames, units, rng),
        **segment_scores(scores, units, data.unit_types, np.random.default_rng(seed + 1)),
        "no_hub_correction": segment_scores(q_seg @ m_seg.T, units, data.unit_types, np.random.default_rng(seed + 1)),
        # Close to the run-time keyword_gate: units with a spoken keyword first, by learned score (single-word
        # keywords here; the Retriever also matches phrases such as "thank you").
        "keyword_gated": segment_scores(scores + 1e3 * (keyword_scores(data, test) > 0), units, data.unit_types,
                                        np.random.default_rng(seed + 1)),
    }
    if robustness:
        nf, ns = encode_queries(speech, data, test, noisy=True)
        out["noise_10db"] = {"frame": frame_accuracy(nf, m_frames, units, np.random.default_rng(seed)),
                             **segment_scores(ns @ m_seg.T - hub, units, data.unit_types, np.random.default_rng(seed + 1))}
        if transcripts:
            sub = [i for i in test if i in transcripts]
            su = [data.items[i].unit for i in sub]
            af, asg = encode_queries(speech, data, sub, transcripts=transcripts)
            cf, csg = encode_queries(speech, data, sub)
            out["asr_subset"] = {
                "n": len(sub),
                "asr": {"frame": frame_accuracy(af, m_frames, su, np.random.default_rng(seed)),
                        **segment_scores(asg @ m_seg.T - hub, su, data.unit_types, np.random.default_rng(seed + 1))},
                "true_text": {"frame": frame_accuracy(cf, m_frames, su, np.random.default_rng(seed)),
                              **segment_scores(csg @ m_seg.T - hub, su, data.unit_types, np.random.default_rng(seed + 1))},
                "keyword_asr": segment_scores(keyword_scores(data, sub, transcripts), su, data.unit_types,
                                              np.random.default_rng(seed + 1)),
            }
        # Threshold on half the held-out units, precision/recall on the other half.
        best, arg = scores.max(1), scores.argmax(1)
        correct = np.array([data.unit_types[a] == data.unit_types[u] for a, u in zip(arg, units, strict=True)])
        fit = np.array([u % 2 == 0 for u in units])
        t, p_fit, r_fit = choose_threshold(best[fit], correct[fit])
        p, r = precision_recall(best[~fit], correct[~fit], t)
        out["threshold"] = {"threshold": t, "precision_fit": p_fit, "recall_fit": r_fit, "precision": p, "recall": r,
                            "criterion": "best F1 of type-correct retrieval on even units; P/R on odd units"}
    return out


def baselines(data: RetrievalData, seed: int = 0) -> dict[str, dict[str, float]]:
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    units = [data.items[i].unit for i in test]
    rng = np.random.default_rng(seed)
    # Random: frame level searches random scores; segment level ranks all units at random.
    fake = [np.zeros((len(data.motion[u]), 1)) for u in units]
    rand = {"frame": frame_accuracy(fake, [np.zeros((len(m), 1)) for m in data.motion], units, rng, random_scores=True),
            **segment_scores(np.zeros((len(test), len(data.unit_ids))), units, data.unit_types, np.random.default_rng(seed + 1))}
    kw = segment_scores(keyword_scores(data, test), units, data.unit_types, np.random.default_rng(seed + 1))
    q = data.sent_emb[[data.sentence_of[i] for i in test]]
    desc = segment_scores(q @ data.desc_emb.T, units, data.unit_types, np.random.default_rng(seed + 1))
    cent = segment_scores(q @ type_centroids(data).T, units, data.unit_types, np.random.default_rng(seed + 1))
    return {"random": rand, "keyword": kw, "minilm_description": desc, "minilm_type_centroid": cent,
            "ceiling": ceilings(data)}


def type_centroids(data: RetrievalData) -> NDArray:
    """(units, 384): per unit, the normalised mean MiniLM embedding of its type's training sentences and library texts.

    The strongest text-only baseline without learning: it sees all the text our model trains on.
    """
    types = data.type_of
    acc = np.zeros((types.max() + 1, data.sent_emb.shape[1]))
    for i, it in enumerate(data.items):
        if it.split == "train":
            acc[types[it.unit]] += data.sent_emb[data.sentence_of[i]]
    for u, emb in enumerate(data.alt_emb):
        acc[types[u]] += emb.sum(0)
    acc /= np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-9)
    return acc[types]


def ceilings(data: RetrievalData) -> dict[str, float]:
    """The best any method can score on these queries. A held-out sentence spoken by units of several types
    (e.g. "I have a question." for both RAISE_LEFT_HAND and RAISE_RIGHT_HAND) can name only one type; one spoken
    by several units can name only one unit, unless the clip's length (the speech was timed to the motion) tells
    them apart; mirrored units have equal lengths."""
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    by_text: dict[str, list[int]] = {}
    for i in test:
        by_text.setdefault(data.items[i].text, []).append(data.items[i].unit)
    n = len(test)
    type_best = sum(max(np.unique([data.unit_types[u] for u in us], return_counts=True)[1]) for us in by_text.values())
    lens = [len(m) for m in data.motion]
    return {"type_top1": type_best / n, "top1_text_only": len(by_text) / n,
            "top1_text_and_length": sum(len({lens[u] for u in us}) for us in by_text.values()) / n}
