"""The gesture / no-gesture margin (neutral sentences count as much as gesture ones) and the transcripts' cache."""

from pathlib import Path
from types import SimpleNamespace
from typing import cast

import numpy as np

from gesticulate.retrieval.data import Item, RetrievalData
from gesticulate.retrieval.evaluate import decision_at, gesture_decision, load_transcripts, save_transcripts
from gesticulate.transcript.words import Word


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


def test_cached_transcripts_follow_their_clip_when_the_data_set_grows(tmp_path: Path) -> None:
    # A rebuilt data set (more sentences) shifts the items' indices; each transcript must stay with its own clip.
    a = Item(text="Two of them.", type="FINGERS_TWO", voice="en-us+m3", pitch=50, rate=160, split="test")
    b = Item(text="The soup is hot.", type="", voice="en-gb-x-rp+m1", pitch=35, rate=170, split="test")
    c = Item(text="A new sentence.", type="", voice="en-us+f4", pitch=45, rate=150, split="test")
    before = cast(RetrievalData, SimpleNamespace(items=[a, b]))
    save_transcripts(before, {0: [Word("two", 0.1, 0.3)], 1: [Word("soup", 0.2, 0.5)]}, "Engine", tmp_path)
    after = cast(RetrievalData, SimpleNamespace(items=[c, a, b]))
    heard = load_transcripts(after, tmp_path)
    assert sorted(heard) == [1, 2]
    assert heard[1][0].text == "two" and heard[2][0].text == "soup"


def test_decision_figures_count_placed_gestures_wrong_types_and_neutral_ones() -> None:
    # Types 0 and 1, neutral = 2. Scores at or above 0.5 are placed.
    scores = np.array([0.9, 0.6, 0.4, 0.7, 0.2])
    best = np.array([0, 1, 0, 1, 0])
    labels = [0, 0, 1, 2, 2]  # placed: a right type, a wrong type, a neutral sentence; missed: one gesture
    p, r, wrong = decision_at(0.5, scores, best, labels, 2, np.ones(5, bool))
    assert (p, r, wrong) == (2 / 3, 2 / 3, 1 / 3)
    assert decision_at(0.5, scores, best, labels, 2, np.array([1, 0, 0, 0, 1], bool)) == (1.0, 1.0, 0.0)
