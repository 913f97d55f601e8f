"""Placement's word rules (a negated word places nothing, no unit anchored on a function word) against none.

Usage:
  python benchmarks/bench_placement_rules.py [--asr N] [--json out.json]

Both settings of the shipped retriever (``Retriever.word_rules``) in one run, on:
- the held-out sentences in the held-out voice (build/retrieval, `gesticulate train retrieval` builds it): gesture /
  no gesture as placement decides it, at the shipped margin (threshold.json), precision / recall / wrong-type share on
  the odd-hash half (the protocol of models/retrieval/metrics.json's placement_decision), on their true words and on
  N of them recognised (the recogniser's transcripts are cached in build/retrieval);
- the BEAT2 take, recognised and by its TextGrid: precision and recall against data/beat2_labels.json, placements
  a minute, every placement.
Nothing here is timed.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gesticulate.paths import default_data_root
from gesticulate.retrieval.cli_commands import eval_semantic
from gesticulate.retrieval.data import load
from gesticulate.retrieval.evaluate import decision_at, fit_half, placement_scores, transcribe
from gesticulate.retrieval.inference import Retriever


def held_out(retriever: Retriever, margin: float, n_asr: int) -> dict[str, object]:
    data = load()
    test = [i for i, it in enumerate(data.items) if it.split == "test"]
    labels = [data.label(i) for i in test]
    n_types = len(data.types)
    odd = ~fit_half(data, test)
    scores, kinds = placement_scores(retriever, data, test)
    p, r, wrong = decision_at(margin, scores, kinds, labels, n_types, odd)
    neutral = (np.array(labels) == n_types) & odd
    out: dict[str, object] = {"n": int(odd.sum()), "precision": p, "recall": r, "wrong_type_share": wrong,
                              "neutral_placed": float((scores[neutral] >= margin).mean())}
    heard = transcribe(data, n_asr)
    sub = [i for i in test if i in heard]
    s_scores, s_kinds = placement_scores(retriever, data, sub, heard)
    p, r, wrong = decision_at(margin, s_scores, s_kinds, [data.label(i) for i in sub], n_types, np.ones(len(sub), bool))
    out["recognised"] = {"n": len(sub), "precision": p, "recall": r, "wrong_type_share": wrong}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--asr", type=int, default=240, help="held-out sentences to recognise (cached)")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args()
    shipped = Retriever()
    margin = float(shipped.margin or 0.0)
    report: dict[str, object] = {"margin": margin}
    for rules in (False, True):
        name = "word rules" if rules else "no word rules (before)"
        loose = Retriever(margin=float("-inf"), word_rules=rules)  # every window kept: the margin is applied after
        row: dict[str, object] = {"held_out": held_out(loose, margin, a.asr)}
        for words in ("recognised", "aligned"):
            beat2 = eval_semantic(default_data_root(), words, retriever=Retriever(word_rules=rules))
            row[f"beat2_{words}"] = {k: beat2[k] for k in ("placements", "per_minute", "precision", "recall", "placed")}
        report[name] = row
        print(name, json.dumps(row, indent=1))
    print("\n| setting | held-out P / R / wrong | neutral placed | recognised (n) P / R / wrong | BEAT2 recognised "
          "P / R / per min | BEAT2 TextGrid P / R / per min |\n|---|---|---|---|---|---|")
    for name, row in report.items():
        if not isinstance(row, dict):
            continue
        h, s = row["held_out"], row["held_out"]["recognised"]
        b, t = row["beat2_recognised"], row["beat2_aligned"]
        print(f"| {name} | {h['precision']:.3f} / {h['recall']:.3f} / {h['wrong_type_share']:.3f} | "
              f"{h['neutral_placed']:.3f} | ({s['n']}) {s['precision']:.3f} / {s['recall']:.3f} / "
              f"{s['wrong_type_share']:.3f} | {b['precision']:.2f} / {b['recall']:.2f} / {b['per_minute']} | "
              f"{t['precision']:.2f} / {t['recall']:.2f} / {t['per_minute']} |")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
