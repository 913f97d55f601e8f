"""A few training steps on a toy data set, export and the evaluation's tables: the whole path runs."""

from dataclasses import replace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.retrieval.config import ModelConfig, RetrievalConfig, TrainConfig  # noqa: E402
from gesticulate.retrieval.data import NULL, Item, RetrievalData, spread_words  # noqa: E402


def toy_data(seed: int = 0) -> RetrievalData:
    rng = np.random.default_rng(seed)
    types = ["BIG", "HELLO", "SMALL"]
    kws = [("big",), ("hello",), ("small",)]
    items, audio, words, sents = [], [], [], []
    for k, t in enumerate([*types, NULL]):
        for j in range(8):
            text = f"{kws[k][0] if k < 3 else 'plain'} words number {j} {t.lower()}"
            split = "test" if j < 2 else "train"
            items.append(Item(text, t, "v", 40, 150, split))
            n = int(rng.integers(40, 90))
            audio.append(rng.normal(-4, 1, (n, 44)).astype(np.float16))
            words.append(spread_words(text, (0.1, n / 30 - 0.1)))
            sents.append(text)
    unit_types = [t for t in types for _ in range(3)]
    motion = [rng.normal(size=(int(rng.integers(50, 80)), 316)).astype(np.float16) for _ in unit_types]
    word_vecs = [rng.normal(size=(len(w), 384)).astype(np.float32) for w in words]
    emb = rng.normal(size=(len(sents), 384)).astype(np.float32)
    emb /= np.linalg.norm(emb, axis=1, keepdims=True)
    noisy = {i: a for i, (a, it) in enumerate(zip(audio, items, strict=True)) if it.split == "test"}
    return RetrievalData(items, audio, noisy, words, sents, list(range(len(items))), emb, word_vecs, motion,
                         [f"{i}_{t}" for i, t in enumerate(unit_types)], unit_types, [kws[types.index(t)] for t in unit_types],
                         types, kws, rng.normal(size=(3, 384)).astype(np.float32))


def test_train_export_and_evaluate_a_toy_model(tmp_path) -> None:
    from gesticulate.retrieval.evaluate import baselines, evaluate_model
    from gesticulate.retrieval.export import export_onnx
    from gesticulate.retrieval.train import STATE, train

    data = toy_data()
    small = ModelConfig(width=16, frame_dim=8, seg_dim=16, motion_pca=8, n_keywords=3, n_types=3, word_hidden=16,
                        motion_low_layers=2,
                        motion_high_convs=3, speech_layers=1)
    cfg = RetrievalConfig(model=small, train=TrainConfig(minutes=1.0, max_steps=4, batch=3, threads=1, neutral_batch=2))
    res = train(cfg, data, tmp_path / "run", log_every=1)
    assert res.steps == 4 and np.isfinite(res.final_loss) and (tmp_path / "run" / STATE).is_file()
    # Resuming continues from the saved step instead of starting again.
    more = train(replace(cfg, train=replace(cfg.train, max_steps=6)), data, tmp_path / "run", resume=True)
    assert more.steps == 6
    export_onnx(tmp_path / "run", tmp_path / "onnx")
    report = evaluate_model(tmp_path / "onnx", data, robustness=True)
    assert 0.0 <= report["type_top1"] <= 1.0 and 0.0 <= report["frame"] <= 1.0 and 0.0 <= report["frame_in_context"] <= 1.0
    g = report["gesture"]
    assert 0.0 <= g["precision"] <= 1.0 and 0.0 <= g["recall"] <= 1.0
    base = baselines(data)
    # Every toy sentence names its type's keyword: keyword matching is exact.
    assert base["keyword"]["type_top1"] == 1.0 and set(base["keyword"]["gesture"]) >= {"precision", "recall", "margin"}


def test_the_frame_level_trains_on_clips_read_in_context(tmp_path) -> None:
    from gesticulate.retrieval.augment import AugmentConfig
    from gesticulate.retrieval.train import train

    small = ModelConfig(width=16, frame_dim=8, seg_dim=16, motion_pca=8, n_keywords=3, n_types=3, word_hidden=16,
                        motion_low_layers=2, motion_high_convs=3, speech_layers=1)
    tc = TrainConfig(minutes=1.0, max_steps=3, batch=3, threads=1, neutral_batch=2, augment=AugmentConfig(p_context=1.0))
    res = train(RetrievalConfig(model=small, train=tc), toy_data(), tmp_path / "run", log_every=1)
    assert res.steps == 3 and np.isfinite(res.final_loss)
