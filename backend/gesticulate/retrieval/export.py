"""Export of trained encoders to ONNX and of the library's precomputed embeddings (torch at build time only)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

from gesticulate.paths import MODELS_DIR
from gesticulate.retrieval.batches import MotionStats
from gesticulate.retrieval.config import RetrievalConfig
from gesticulate.retrieval.data import RetrievalData, with_model_text
from gesticulate.retrieval.inference import TEXT_DIR
from gesticulate.retrieval.train import load_model

OUT_DIR = MODELS_DIR / "retrieval"
SPEECH_ONNX = "speech_encoder.onnx"
MOTION_ONNX = "motion_encoder.onnx"
LIBRARY_NPZ = "library_embeddings.npz"
LIBRARY_JSON = "library_units.json"
NULL_NPY = "null.npy"  # the no-gesture point, beside each exported model
TYPES_NPY = "types.npy"  # the type points (models with n_types)
ANCHOR_HALF = 5  # frames either side of a unit's one-third point kept as its placement anchor


class _Speech(nn.Module):
    def __init__(self, enc: nn.Module) -> None:
        super().__init__()
        self.enc = enc

    def forward(self, audio: Tensor, text: Tensor, sentence: Tensor) -> tuple[Tensor, Tensor]:
        return self.enc(audio, text, sentence, None)


class _SpeechKeywords(_Speech):
    def forward(self, audio: Tensor, text: Tensor, sentence: Tensor, keywords: Tensor) -> tuple[Tensor, Tensor]:  # type: ignore[override]
        return self.enc(audio, text, sentence, None, keywords)


class _Motion(nn.Module):
    """The motion encoder with its input standardisation inside, so raw motion features go in."""

    mean: Tensor
    std: Tensor
    basis: Tensor

    def __init__(self, enc: nn.Module, stats: MotionStats) -> None:
        super().__init__()
        self.enc = enc
        self.register_buffer("mean", torch.from_numpy(stats.mean))
        self.register_buffer("std", torch.from_numpy(stats.std))
        self.project = stats.basis is not None
        self.register_buffer("basis", torch.from_numpy(stats.basis if stats.basis is not None else np.zeros((1, 1), np.float32)))

    def forward(self, motion: Tensor) -> tuple[Tensor, Tensor]:
        z = (motion - self.mean) / self.std
        return self.enc(z @ self.basis if self.project else z, None)


def export_onnx(folder: Path, out: Path) -> RetrievalConfig:
    cfg, model, stats = load_model(folder)
    out.mkdir(parents=True, exist_ok=True)
    t = 40
    m = cfg.model
    inputs: tuple[Tensor, ...] = (torch.zeros(1, t, m.audio_dim), torch.zeros(1, t, m.text_dim), torch.zeros(1, m.text_dim))
    names = ["audio", "text", "sentence"]
    speech: nn.Module = _Speech(model.speech)
    if m.n_keywords:
        inputs, names, speech = (*inputs, torch.zeros(1, m.n_keywords)), [*names, "keywords"], _SpeechKeywords(model.speech)
    with torch.no_grad():
        torch.onnx.export(
            speech, inputs, str(out / SPEECH_ONNX), input_names=names, output_names=["frames", "segment"],
            dynamic_axes={"audio": {1: "T"}, "text": {1: "T"}, "frames": {1: "T"}}, opset_version=17, dynamo=False,
        )
        torch.onnx.export(
            _Motion(model.motion, stats), (torch.zeros(1, t, m.motion_dim),), str(out / MOTION_ONNX),
            input_names=["motion"], output_names=["frames", "segment"],
            dynamic_axes={"motion": {1: "T"}, "frames": {1: "T"}}, opset_version=17, dynamo=False,
        )
    cfg.save(out / "config.json")
    np.save(out / NULL_NPY, model.null_point().detach().numpy().astype(np.float32))
    if m.n_types:
        np.save(out / TYPES_NPY, model.type_points().detach().numpy().astype(np.float32))
    return cfg


def library_embeddings(out: Path, data: RetrievalData) -> None:
    """Segment embeddings of every unit, frame embeddings around its one-third point and its hubness
    correction (``evaluate.hub_bias``), float16."""
    import onnxruntime as ort

    from gesticulate.retrieval.evaluate import hub_bias
    from gesticulate.retrieval.inference import SpeechQueryEncoder

    sess = ort.InferenceSession(str(out / MOTION_ONNX), providers=["CPUExecutionProvider"])
    segs, anchors = [], []
    for mot in data.motion:
        frames, seg = sess.run(None, {"motion": mot.astype(np.float32)[None]})
        c = len(mot) // 3
        idx = np.clip(np.arange(c - ANCHOR_HALF, c + ANCHOR_HALF + 1), 0, len(mot) - 1)
        segs.append(seg[0])
        anchors.append(frames[0, idx])
    seg16 = np.stack(segs).astype(np.float16)
    from gesticulate.retrieval.config import RetrievalConfig
    from gesticulate.retrieval.inference import KeywordIndex

    cfg = RetrievalConfig.load(out / "config.json")
    data = with_model_text(data, out)
    keywords = KeywordIndex(data.type_keywords if cfg.model.n_keywords else [])
    hub = hub_bias(SpeechQueryEncoder(out / SPEECH_ONNX), data, seg16.astype(np.float32), keywords)
    null = np.load(out / NULL_NPY)
    extra = {"types": np.load(out / TYPES_NPY).astype(np.float16)} if (out / TYPES_NPY).is_file() else {}
    np.savez_compressed(out / LIBRARY_NPZ, segment=seg16, anchor=np.stack(anchors).astype(np.float16), hub=hub.astype(np.float16),
                        null=null.astype(np.float16), **extra)
    for name in (NULL_NPY, TYPES_NPY):
        (out / name).unlink(missing_ok=True)
    from gesticulate.library import load_library

    lib = load_library()
    units = [lib.get(uid) for uid in data.unit_ids]
    if any(u.frames != len(m) for u, m in zip(units, data.motion, strict=True)):
        raise ValueError("the library changed since the retrieval data were built")
    (out / LIBRARY_JSON).write_text(json.dumps(units_doc(units, data)) + "\n")


def units_doc(units: list, data: RetrievalData) -> dict:
    """Per unit its id, type, length, side and mirrored twin (the same gesture on the other hand); the types'
    keywords in the order the speech encoder's keyword input takes them."""
    key = {(u.origin, u.variant.removesuffix(", mirrored left-right")): u.id for u in units if not u.mirrored}
    twin: dict[str, str] = {}
    for u in units:
        if u.mirrored:
            orig = key.get((u.origin, u.variant.removesuffix(", mirrored left-right")))
            if orig is not None:
                twin[u.id], twin[orig] = orig, u.id
    return {
        "units": [{"id": u.id, "type": u.type, "frames": u.frames, "fps": u.fps, "side": u.side, "twin": twin.get(u.id)}
                  for u in units],
        "types": [{"name": t, "keywords": list(k)} for t, k in zip(data.types, data.type_keywords, strict=True)],
    }


def export(folder: Path, data: RetrievalData, out: Path = OUT_DIR) -> None:
    export_onnx(folder, out)
    shutil.rmtree(out / TEXT_DIR, ignore_errors=True)
    if (folder / TEXT_DIR).is_dir():  # the run's tuned MiniLM: the speech encoder reads its features
        # Its tokenizer is the shared one (models/text): a run folder written before that was so holds a copy.
        shutil.copytree(folder / TEXT_DIR, out / TEXT_DIR, ignore=shutil.ignore_patterns("tokenizer.json"))
    library_embeddings(out, data)
