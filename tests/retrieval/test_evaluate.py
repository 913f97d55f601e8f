"""The gesture / no-gesture margin: chosen so that neutral sentences count as much as gesture ones."""

import numpy as np

from gesticulate.retrieval.evaluate import gesture_decision


def test_margin_weighs_neutral_sentences_as_much_as_gesture_ones() -> None:
    # 90 % gesture sentences (label 0), scored 0.2-1.0; 10 % neutral (label 1 = no gesture), scored 0.0-0.5.
    # The best F1 places nearly everything; balanced accuracy refuses most neutral ones.
    rng = np.random.default_rng(0)
    pos, neg = rng.uniform(0.2, 1.0, 900), rng.uniform(0.0, 0.5, 100)
    scores = np.concatenate([pos, neg])
    labels = [0] * 900 + [1] * 100
    fit = np.arange(1000) % 2 == 0
    out = gesture_decision(scores, np.zeros(1000, int), labels, 1, fit)
    margin = float(out["margin"])
    placed_neutral = float((neg >= margin).mean())
    assert 0.2 < margin < 0.5
    assert placed_neutral < 0.3
    assert float(out["recall"]) > 0.6
    assert "balanced accuracy" in str(out["criterion"])
