"""``gesticulate train retrieval`` and ``eval retrieval``: data, the full model, the ablations, the tables."""

from __future__ import annotations

import json
import time
from dataclasses import replace

from gesticulate.retrieval.data import BUILD_DIR, RetrievalData

RUNS_DIR = BUILD_DIR / "runs"


def _data(workers: int) -> RetrievalData:
    from gesticulate.retrieval.data import build, load

    if not (BUILD_DIR / "data.npz").is_file():
        build(workers=workers)
    return load()


def train_all(minutes: float, steps: int, ablation_minutes: float, ablation_steps: int, ablations: list[str],
              threads: int = 2, workers: int = 2, ablation_width: int = 0) -> dict[str, dict[str, float]]:
    """Train the full model (exported to models/retrieval) and each ablation with the short budget."""
    from gesticulate.retrieval.config import RetrievalConfig, TrainConfig, ablation
    from gesticulate.retrieval.evaluate import evaluate_model
    from gesticulate.retrieval.export import OUT_DIR, export, export_onnx
    from gesticulate.retrieval.train import train

    t0 = time.time()
    data = _data(workers)
    print(f"data: {len(data.items)} items, {len(data.unit_ids)} units ({time.time() - t0:.0f} s)", flush=True)
    done: dict[str, dict[str, float]] = {}
    base = RetrievalConfig(train=TrainConfig(minutes=minutes, max_steps=steps, threads=threads))
    if minutes > 0:
        res = train(base, data, RUNS_DIR / "full")
        export(RUNS_DIR / "full", data, OUT_DIR)
        report = evaluate_model(OUT_DIR, data, robustness=True)
        (OUT_DIR / "threshold.json").write_text(json.dumps(report["threshold"], indent=1) + "\n")
        done["full"] = {"steps": res.steps, "seconds": round(res.seconds, 1)}
        print(f"full: {res.steps} steps in {res.seconds:.0f} s; segment top-1 {report['top1']:.3f}, frame {report['frame']:.3f}",
              flush=True)
    short = replace(base, train=replace(base.train, minutes=ablation_minutes, max_steps=ablation_steps))
    if ablation_width:
        # Smaller ablation models train more steps in the same minutes; compare them with "full_short", not "full".
        short = replace(short, model=replace(short.model, width=ablation_width))
    for name in ablations:
        cfg = ablation(name.removesuffix("_short") if name == "full_short" else name, short)
        cfg = replace(cfg, name=name)
        res = train(cfg, data, RUNS_DIR / name)
        export_onnx(RUNS_DIR / name, RUNS_DIR / name / "onnx")
        done[name] = {"steps": res.steps, "seconds": round(res.seconds, 1)}
        print(f"{name}: {res.steps} steps in {res.seconds:.0f} s", flush=True)
    path = BUILD_DIR / "train_summary.json"
    old = json.loads(path.read_text()) if path.is_file() else {}
    path.write_text(json.dumps(old | done, indent=1) + "\n")
    return done


def eval_all(asr_items: int = 0) -> dict[str, object]:
    from gesticulate.retrieval.evaluate import baselines, evaluate_model, load_transcripts, transcribe
    from gesticulate.retrieval.export import OUT_DIR

    data = _data(2)
    transcripts = transcribe(data, asr_items) if asr_items > 0 else load_transcripts()
    out: dict[str, object] = {"table1": baselines(data)}
    out["table1"]["ours"] = evaluate_model(OUT_DIR, data, robustness=True, transcripts=transcripts)  # type: ignore[index]
    table5: dict[str, object] = {}
    for run in sorted(RUNS_DIR.glob("*/onnx")):
        if run.parent.name != "full":
            table5[run.parent.name] = evaluate_model(run, data)
    out["table5"] = table5
    out["runtime"] = query_cost()
    out["split"] = {
        "train_items": sum(it.split == "train" for it in data.items), "test_items": sum(it.split == "test" for it in data.items),
        "test_sentences": len({it.text for it in data.items if it.split == "test"}),
        "train_voices": sorted({it.voice for it in data.items if it.split == "train"}),
        "test_voices": sorted({it.voice for it in data.items if it.split == "test"}),
    }
    return out


def format_tables(r: dict) -> str:
    def row(name: str, d: dict) -> str:
        def pc(k: str) -> str:
            return f"{100 * d[k]:6.2f}" if k in d else "   n/a"

        return f"{name:40s} {pc('frame')}  {pc('type_top1')}  {pc('top1')}  {pc('top5')}"

    head = f"{'':40s} {'frame':>6s}  {'type1':>6s}  {'unit1':>6s}  {'top5':>6s}"
    t1 = r["table1"]
    lines = ["Table 1 (held-out sentences x held-out voice), %; type1 = retrieved unit of the true type (headline)", head]
    c = t1["ceiling"]
    lines.append(f"{'ceiling (ambiguous sentences)':40s}    n/a  {100 * c['type_top1']:6.2f}  "
                 f"{100 * c['top1_text_and_length']:6.2f}     n/a  (unit1 from text alone: {100 * c['top1_text_only']:.2f})")
    for k in ("random", "keyword", "minilm_description", "minilm_type_centroid", "ours"):
        lines.append(row(k, t1[k]))
    ours = t1["ours"]
    lines.append(row("ours without hubness correction", ours["no_hub_correction"]))
    lines.append(row("ours, keyword-gated (run time)", ours["keyword_gated"]))
    lines.append(row("ours, audio + 10 dB SNR noise", ours["noise_10db"]))
    if "asr_subset" in ours:
        a = ours["asr_subset"]
        lines.append(row(f"ours, pocketsphinx text (n={a['n']})", a["asr"]))
        lines.append(row(f"ours, true text, same {a['n']}", a["true_text"]))
        lines.append(row(f"keyword, pocketsphinx text (n={a['n']})", a["keyword_asr"]))
    lines += ["", "Table 5 (ablations, short budget; compare with full_short), %", head]
    for k, v in r["table5"].items():
        lines.append(row(k, v))
    rt = r.get("runtime")
    if rt:
        lines += ["", f"query cost: {rt['ms_per_window']} ms per window; {rt['audio_s']} s transcript ({rt['words']} words, "
                  f"{rt['windows']} windows): features {rt['features_s']} s + retrieval {rt['retrieve_s']} s; "
                  f"{rt['placements']} placements, {rt['placements_on_topic']} on topic"]
    th = ours["threshold"]
    lines += ["", f"threshold {th['threshold']:.3f}: precision {100 * th['precision']:.1f} %, recall {100 * th['recall']:.1f} % "
              f"({th['criterion']})"]
    return "\n".join(lines)


def query_cost(seconds: float = 60.0) -> dict[str, float]:
    """Run-time cost of ``Retriever.retrieve`` on a transcript of held-out speech about ``seconds`` long."""
    import numpy as np

    from gesticulate.audio.features import audio_features
    from gesticulate.retrieval.data import LIB_AUDIO_DIR, audio_path, load, load_speech
    from gesticulate.retrieval.inference import WINDOW_WORDS, Retriever
    from gesticulate.transcript.words import Word

    data = load()
    retriever = Retriever()
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    order = np.random.default_rng(3).permutation(test)
    waves, words, spans, t = [], [], [], 0.0
    for i in order:
        it = data.items[i]
        uid = data.unit_ids[it.unit]
        path = audio_path(uid, it)
        y = load_speech(path if path.is_file() else LIB_AUDIO_DIR / f"{uid}_{it.sentence}.wav")
        words += [Word(w.text, w.start + t, w.end + t) for w in data.words[i]]
        spans.append((t, t + len(y) / 16000, data.unit_types[it.unit]))
        waves.append(y)
        t += len(y) / 16000
        if t >= seconds:
            break
    audio = np.concatenate(waves)
    t0 = time.perf_counter()
    feats = audio_features(audio)
    t1 = time.perf_counter()
    placements = retriever.retrieve_features(words, feats)
    t2 = time.perf_counter()
    windows = sum(max(1, len(words) - n + 1) for n in WINDOW_WORDS)
    # A placement is on topic when its matched word lies in a sentence of the unit's type.
    on_topic = sum(any(a <= words[p.word].start < b and p.type == ty for a, b, ty in spans) for p in placements)
    return {"audio_s": round(t, 1), "words": len(words), "windows": windows, "features_s": round(t1 - t0, 2),
            "retrieve_s": round(t2 - t1, 2), "ms_per_window": round(1000 * (t2 - t1) / windows, 2),
            "placements": len(placements), "placements_on_topic": on_topic, "sentences": len(spans)}
