"""``gesticulate train retrieval`` and ``eval retrieval``: data, the full model, the ablations, the tables;
and the semantic evaluation on the BEAT2 take (labels against placements)."""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gesticulate.paths import BEAT2_TAKE, REPO_ROOT
from gesticulate.retrieval.config import TextTuneConfig
from gesticulate.retrieval.data import BUILD_DIR, RetrievalData

if TYPE_CHECKING:  # run-time retrieval loads onnxruntime: imported where it runs
    from gesticulate.retrieval.inference import Retriever

RUNS_DIR = BUILD_DIR / "runs"
OLD_MODEL_DIR = REPO_ROOT / "build" / "retrieval-old"  # a copy of the previous models/retrieval, for its row
TUNE_TEXT = TextTuneConfig()  # the full model's MiniLM tuning by default
LABEL_TOLERANCE_S = 0.6  # a placement's word within this of a labelled word counts for it


def _data(workers: int) -> RetrievalData:
    from gesticulate.retrieval.data import build, load

    if not (BUILD_DIR / "data.npz").is_file():
        build(workers=workers)
    return load()


def tune_text(run: Path, data: RetrievalData, cfg: TextTuneConfig) -> dict[str, float]:
    """The tuned MiniLM of a run (``retrieval/text_tuning.py``) into ``run/text``; kept where it is there already."""
    from gesticulate.retrieval.inference import HEAD_NPZ, TEXT_DIR
    from gesticulate.retrieval.text_tuning import export_text, tune

    if (run / TEXT_DIR).is_dir():
        path = run / TEXT_DIR / "tune_result.json"
        return json.loads(path.read_text()) if path.is_file() else {}
    work = run.parent / f"{run.name}-text"
    res = tune(data, work, cfg)
    export_text(work / "hf", run / TEXT_DIR)
    for name in ("tune_config.json", "tune_result.json", HEAD_NPZ):
        shutil.copy(work / name, run / TEXT_DIR / name)
    return res


def train_all(minutes: float, steps: int, ablation_minutes: float, ablation_steps: int, ablations: list[str],
              threads: int = 2, workers: int = 2, ablation_width: int = 0, resume: bool = True,
              text: TextTuneConfig | None = TUNE_TEXT, init: Path | None = None, seed: int = 0,
              runs: Path = RUNS_DIR, out: Path | None = None,
              frame_context: float | None = None) -> dict[str, dict[str, float]]:
    """Train the full model (exported to ``out``, models/retrieval by default) and each ablation with the short
    budget, all in the ``runs`` folder (another folder and seed let a second seed train beside the first).

    The full model first tunes its MiniLM (``text``; None: the shared MiniLM's features), then trains its towers
    on the tuned features, from ``init``'s weights where given. A run interrupted midway resumes from its last
    checkpoint (``resume``). ``frame_context``: ``AugmentConfig.p_context`` where given."""
    from gesticulate.retrieval.config import ModelConfig, RetrievalConfig, TrainConfig, ablation
    from gesticulate.retrieval.evaluate import evaluate_model, window_decision
    from gesticulate.retrieval.export import OUT_DIR, export, export_onnx
    from gesticulate.retrieval.train import train

    t0 = time.time()
    data = _data(workers)
    print(f"data: {len(data.items)} clips, {len(data.unit_ids)} units, {len(data.types)} types ({time.time() - t0:.0f} s)",
          flush=True)
    done: dict[str, dict[str, float]] = {}
    out = OUT_DIR if out is None else out
    base = RetrievalConfig(model=ModelConfig(n_keywords=len(data.types), n_types=len(data.types)),
                           train=TrainConfig(minutes=minutes, max_steps=steps, threads=threads, seed=seed))
    if frame_context is not None:
        base = replace(base, train=replace(base.train, augment=replace(base.train.augment, p_context=frame_context)))
    if minutes > 0:
        if text is not None:
            tuned = tune_text(runs / "full", data, replace(text, threads=threads, seed=seed))
            print(f"text: {tuned}", flush=True)
        res = train(base, data, runs / "full", resume=resume, init=init)
        export(runs / "full", data, out)
        report = evaluate_model(out, data)
        (out / "threshold.json").write_text(json.dumps(window_decision(out, data), indent=1) + "\n")
        done["full"] = {"steps": res.steps, "seconds": round(res.seconds, 1)}
        print(f"full: {res.steps} steps in {res.seconds:.0f} s; type top-1 {report['type_top1']:.3f}, "
              f"frame {report['frame']:.3f} / in context {report['frame_in_context']:.3f}", flush=True)
    short = replace(base, train=replace(base.train, minutes=ablation_minutes, max_steps=ablation_steps))
    if ablation_width:
        # Smaller ablation models train more steps in the same minutes; compare them with "full_short", not "full".
        short = replace(short, model=replace(short.model, width=ablation_width))
    for name in ablations:
        cfg = ablation(name.removesuffix("_short") if name == "full_short" else name, short)
        cfg = replace(cfg, name=name)
        res = train(cfg, data, runs / name, resume=resume)
        export_onnx(runs / name, runs / name / "onnx")
        done[name] = {"steps": res.steps, "seconds": round(res.seconds, 1)}
        print(f"{name}: {res.steps} steps in {res.seconds:.0f} s", flush=True)
    path = runs / "train_summary.json"
    old = json.loads(path.read_text()) if path.is_file() else {}
    path.write_text(json.dumps(old | done, indent=1) + "\n")
    return done


def evaluate_cached(model_dir: Path, data: RetrievalData) -> dict[str, object]:
    """``evaluate_model``, kept in ``model_dir/eval.json`` with the checksum of the encoders it measured: the
    evaluation is deterministic, so an ablation that was not retrained is not measured again."""
    import zlib

    from gesticulate.retrieval.evaluate import evaluate_model
    from gesticulate.retrieval.export import MOTION_ONNX, SPEECH_ONNX

    crc = zlib.crc32(b"".join((model_dir / name).read_bytes() for name in (SPEECH_ONNX, MOTION_ONNX)))
    path = model_dir / "eval.json"
    if path.is_file():
        doc = json.loads(path.read_text())
        if doc.get("crc") == crc:
            return dict(doc["report"])
    report = evaluate_model(model_dir, data)
    path.write_text(json.dumps({"crc": crc, "report": report}) + "\n")
    return report


def eval_all(asr_items: int = 0, model_dir: Path | None = None, runs: Path = RUNS_DIR) -> dict[str, object]:
    """Table 1 for the model in ``model_dir`` (models/retrieval by default) beside the baselines, and Table 5 for the
    ablations exported in ``runs``."""
    from gesticulate.retrieval.evaluate import baselines, evaluate_model, load_transcripts, transcribe, window_decision
    from gesticulate.retrieval.export import OUT_DIR

    data = _data(2)
    transcripts = transcribe(data, asr_items) if asr_items > 0 else load_transcripts(data)
    table1: dict[str, object] = baselines(data, old_model=OLD_MODEL_DIR)
    model_dir = OUT_DIR if model_dir is None else model_dir
    ours = evaluate_model(model_dir, data, robustness=True, transcripts=transcripts)
    ours["placement_decision"] = window_decision(model_dir, data, transcripts)
    table1["ours"] = ours
    table5: dict[str, object] = {}
    for run in sorted(runs.glob("*/onnx")):
        if run.parent.name != "full":
            table5[run.parent.name] = evaluate_cached(run, data)
    test = [it for it in data.items if it.split == "test"]
    return {
        "table1": table1, "table5": table5, "runtime": query_cost(data),
        "split": {
            "train_clips": sum(it.split == "train" for it in data.items), "test_clips": len(test),
            "test_gesture_sentences": sum(it.type != "" for it in test),
            "test_neutral_sentences": sum(it.type == "" for it in test),
            "types": len(data.types), "units": len(data.unit_ids),
            "train_voices": sorted({it.voice for it in data.items if it.split == "train"}),
            "test_voices": sorted({it.voice for it in test}),
        },
    }


def _pc(d: dict, k: str) -> str:
    return f"{100 * d[k]:6.2f}" if isinstance(d, dict) and k in d else "   n/a"


def format_tables(r: dict) -> str:
    def row(name: str, d: dict) -> str:
        g = d.get("gesture", {})
        wrong = f"{100 * g['wrong_type_share']:6.2f}" if "wrong_type_share" in g else "   n/a"
        return (f"{name:44s} {_pc(d, 'frame')}  {_pc(d, 'frame_in_context')}  {_pc(d, 'type_top1')}  {_pc(d, 'type_top5')}  "
                f"{_pc(g, 'precision')}  {_pc(g, 'recall')}  {wrong}")

    head = (f"{'':44s} {'frame':>6s}  {'in ctx':>6s}  {'type1':>6s}  {'type5':>6s}  {'gest P':>6s}  {'gest R':>6s}  "
            f"{'wrong':>6s}")
    t1 = r["table1"]
    lines = ["Table 1 (held-out sentences x held-out voice), %; type1 = top unit of the true type (headline); "
             "gesture P/R: placed vs neutral sentences; wrong = placed with a wrong type", head]
    names = {"random": "random", "keyword": "keyword matching", "minilm_description": "MiniLM sentence vs type description",
             "minilm_type_centroid": "MiniLM sentence vs type centroid", "old_model": "previous model (issue #4)",
             "ours": "ours"}
    for k, label in names.items():
        if k in t1:
            lines.append(row(label, t1[k]))
    ours = t1["ours"]
    if "text_classifier" in ours:
        lines.append(row("ours, tuned MiniLM's classifier alone", ours["text_classifier"]))
    lines.append(row("ours without hubness correction", ours["no_hub_correction"]))
    lines.append(row("ours, unit cosine only (no type points)", ours["unit_cosine_only"]))
    lines.append(row("ours, keyword-gated", ours["keyword_gated"]))
    lines.append(row("ours, audio + 10 dB SNR noise", ours["noise_10db"]))
    if "asr_subset" in ours:
        a = ours["asr_subset"]
        lines.append(row(f"ours, recognised ({a['engine']}, n={a['n']})", a["asr"]))
        lines.append(row(f"ours, true text, same {a['n']}", a["true_text"]))
        lines.append(row(f"ours, true words as a transcript, same {a['n']}", a["true_words"]))
    lines += ["", "Table 5 (ablations, short budget; compare with full_short), %", head]
    for k, v in r["table5"].items():
        lines.append(row(k, v))
    rt = r.get("runtime")
    if rt:
        lines += ["", f"run time on {rt['audio_s']} s of held-out speech ({rt['sentences']} sentences, {rt['words']} words): "
                  f"{rt['ms_per_window']} ms per window, {rt['placements']} placements ({rt['per_minute']} per minute), "
                  f"{rt['placements_on_topic']} on a sentence of their type"]
    g = ours["gesture"]
    lines += ["", f"no-gesture margin {g['margin']:.3f} on whole sentences: precision {100 * g['precision']:.1f} %, "
              f"recall {100 * g['recall']:.1f} % ({g['criterion']})"]
    w = ours.get("placement_decision")
    if w:
        lines.append(f"as placement decides (run-time windows), margin {w['margin']:.3f}: precision "
                     f"{100 * w['precision']:.1f} %, recall {100 * w['recall']:.1f} %, wrong type "
                     f"{100 * w['wrong_type_share']:.1f} %, neutral sentences placed {100 * w['neutral_placed']:.1f} %")
        if "recognised" in w:
            a = w["recognised"]
            lines.append(f"  recognised ({a['n']} queries), same margin: precision {100 * a['precision']:.1f} %, "
                         f"recall {100 * a['recall']:.1f} %, wrong type {100 * a['wrong_type_share']:.1f} %")
    return "\n".join(lines)


def query_cost(data: RetrievalData, seconds: float = 60.0) -> dict[str, float]:
    """``Retriever.retrieve_features`` on held-out sentences (gesture and neutral) joined to about ``seconds``."""
    from gesticulate.audio.features import audio_features
    from gesticulate.retrieval.data import audio_path, load_speech
    from gesticulate.retrieval.inference import WINDOW_WORDS, Retriever
    from gesticulate.transcript.words import Word

    retriever = Retriever()
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    order = np.random.default_rng(3).permutation(test)
    waves, words, spans, t = [], [], [], 0.0
    for i in order:
        it = data.items[i]
        y = load_speech(audio_path(it))
        words += [Word(w.text, w.start + t, w.end + t) for w in data.words[i]]
        spans.append((t, t + len(y) / 16000, it.type))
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
    on_topic = sum(any(a <= words[p.word].start < b and p.type == ty for a, b, ty in spans) for p in placements)
    return {"audio_s": round(t, 1), "words": len(words), "windows": windows, "features_s": round(t1 - t0, 2),
            "retrieve_s": round(t2 - t1, 2), "ms_per_window": round(1000 * (t2 - t1) / windows, 2),
            "placements": len(placements), "per_minute": round(60 * len(placements) / t, 2),
            "placements_on_topic": on_topic, "sentences": len(spans)}


def eval_semantic(data_root: Path, words_from: str = "recognised", model_dir: Path | None = None,
                  retriever: Retriever | None = None) -> dict[str, object]:
    """The BEAT2 take: the retriever's placements against the labelled words (data/beat2_labels.json); ``retriever``
    (default: the one in ``model_dir``, else models/retrieval) for another setting of the run time.

    A placement counts for a label when its word lies within ``LABEL_TOLERANCE_S`` of the labelled word and has
    its type; precision over placements, recall over labels, placements per minute of speech.
    """
    import soundfile as sf

    from gesticulate.audio.features import audio_features
    from gesticulate.library.texts import load_texts
    from gesticulate.retrieval.inference import DEFAULT_DIR, Retriever
    from gesticulate.transcript.textgrid import read_textgrid
    from gesticulate.transcript.words import normalize_word

    take = data_root / "beat2" / BEAT2_TAKE
    if not take.with_suffix(".wav").is_file():
        raise FileNotFoundError(f"{take}.wav not found")
    audio, rate = sf.read(str(take.with_suffix(".wav")), dtype="float32", always_2d=True)
    audio = audio.mean(axis=1)
    if rate != 16000:
        import librosa

        audio = librosa.resample(audio, orig_sr=rate, target_sr=16000)
    aligned = [w for w in read_textgrid(take.with_suffix(".TextGrid")) if normalize_word(w.text)]
    texts = load_texts()
    labels = [(aligned[lab.word].start, lab.type) for s in texts.beat2 for lab in s.labels]
    engine = "TextGrid alignment"
    said = aligned
    if words_from == "recognised":
        from gesticulate.transcript.engines import AsrConfig, load_recognizer

        rec = load_recognizer(AsrConfig.from_env(threads=1))
        said = [w for w in rec.recognize(audio, 16000) if normalize_word(w.text)]
        engine = type(rec).__name__
    retriever = retriever or Retriever(model_dir=model_dir or DEFAULT_DIR)
    t0 = time.perf_counter()
    placed = retriever.retrieve_features(said, audio_features(audio))
    seconds = time.perf_counter() - t0
    minutes = (aligned[-1].end - aligned[0].start) / 60.0

    def hit(p_time: float, p_type: str, l_time: float, l_type: str) -> bool:
        return p_type == l_type and abs(p_time - l_time) <= LABEL_TOLERANCE_S

    ptimes = [(said[p.word].start, p.type) for p in placed]
    tp = sum(any(hit(pt, pty, lt, lty) for lt, lty in labels) for pt, pty in ptimes)
    found = sum(any(hit(pt, pty, lt, lty) for pt, pty in ptimes) for lt, lty in labels)
    return {
        "take": BEAT2_TAKE, "words": engine, "speech_minutes": round(minutes, 2), "labels": len(labels),
        "placements": len(placed), "per_minute": round(len(placed) / minutes, 2),
        "precision": tp / max(len(placed), 1), "recall": found / max(len(labels), 1), "retrieve_s": round(seconds, 2),
        "placed": [{"word": p.word_text, "time": round(said[p.word].start, 2), "type": p.type, "unit": p.unit,
                    "score": round(p.score, 3)} for p in placed],
        "labelled": [{"time": round(t, 2), "type": ty} for t, ty in labels],
    }


def main(argv: list[str] | None = None) -> int:
    """The full model from a warm start (``--init``, a run folder of the same architecture), which
    ``gesticulate train retrieval`` does not offer: ``python -m gesticulate.retrieval.cli_commands --init DIR``."""
    import argparse

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--minutes", type=float, default=20.0, help="the towers' budget")
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--text-minutes", type=float, default=TextTuneConfig().minutes, help="the MiniLM tuning's budget")
    p.add_argument("--text-epochs", type=float, default=TextTuneConfig().epochs)
    p.add_argument("--init", type=Path, default=None)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args(argv)
    text = replace(TextTuneConfig(), minutes=a.text_minutes, epochs=a.text_epochs)
    print(json.dumps(train_all(a.minutes, a.steps, 0.0, 0, [], threads=a.threads, text=text, init=a.init)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
