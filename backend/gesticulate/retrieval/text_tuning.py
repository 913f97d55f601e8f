"""MiniLM fine-tuned on the library's written sentences as a type classifier (torch + transformers; training only).

Decision: the retriever's text features come from a MiniLM tuned on the training sentences, not from the frozen
one. Frozen, MiniLM's last layer caps type top-1 near 50 % on held-out sentences (logistic regression on its
sentence embedding plus keyword hits: 49.5 %; the retriever on top of it: 54.5 %), and the errors are spread over
the types rather than between a few confusable pairs: the features do not carry what a type means. Tuning all six
layers with a classifier over the types and the no-gesture class moves the meaning into them; the retriever's
towers are then trained on the tuned features as before.

The tuned encoder is exported like ``models/text`` (int8 ONNX, the same tokenizer) into the retrieval model's
``text/`` folder, and the retriever encodes its windows with it instead of the shared encoder: one MiniLM pass per
window as before, so retrieval costs what it did. Training sees each sentence as written and as a transcript would
give it (lower case, no punctuation), with words dropped (recogniser misses) and, some of the time, cut to a
window of 3-7 words around the type's keyword, as the run time's sliding windows see speech.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn
from torch.nn import functional as F

from gesticulate.retrieval.config import TextTuneConfig
from gesticulate.retrieval.data import RetrievalData
from gesticulate.retrieval.inference import HEAD_NPZ, KeywordIndex
from gesticulate.text.export import ONNX_NAME
from gesticulate.transcript.words import normalize_text

LOGIT_SCALE = 10.0  # cosine-like logits: the pooled embedding is unit length, as sentence-transformers' is
WINDOW_WORDS = (3, 7)  # the run time's windows span 3-7 words


def package_dir() -> Path:
    from gesticulate.text.export import package_model_dir

    return package_model_dir()


def _pool(hidden: Tensor, mask: Tensor) -> Tensor:
    m = mask[..., None].float()
    return F.normalize((hidden * m).sum(1) / m.sum(1).clamp(min=1.0), dim=-1)


def variant(text: str, type_index: int, keywords: KeywordIndex, cfg: TextTuneConfig, rng: np.random.Generator) -> str:
    """One training view of a sentence: as written or as a transcript, maybe cut to a window, words dropped."""
    ws = text.split() if rng.random() >= cfg.p_transcript else normalize_text(text)
    if ws and rng.random() < cfg.p_window:
        n = int(rng.integers(WINDOW_WORDS[0], WINDOW_WORDS[1] + 1))
        if type_index < keywords.n:
            anchors = [i for i, w in enumerate(ws) if keywords.word_matches(w, type_index)]
        else:
            anchors = list(range(len(ws)))
        if anchors and len(ws) > n:
            a = int(rng.choice(anchors))
            s = int(rng.integers(max(0, a - n + 1), min(a, len(ws) - n) + 1))
            ws = ws[s : s + n]
    kept = [w for w in ws if rng.random() >= cfg.word_drop]
    return " ".join(kept or ws)


def tune(data: RetrievalData, out: Path, cfg: TextTuneConfig | None = None, items: list[int] | None = None,
         log_every: int = 50) -> dict[str, float]:
    """Fine-tune on the training sentences (``items``: default every training clip); the model goes to ``out/hf``."""
    from transformers import AutoModel, AutoTokenizer

    cfg = cfg or TextTuneConfig()
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tune_config.json").write_text(json.dumps(asdict(cfg), indent=1) + "\n")
    src = package_dir()
    tok = AutoTokenizer.from_pretrained(str(src))
    bert = AutoModel.from_pretrained(str(src))
    n = len(data.types)
    head = nn.Linear(bert.config.hidden_size, n + 1)
    items = items if items is not None else [i for i, it in enumerate(data.items) if it.split == "train"]
    labels = np.array([data.label(i) for i in items])
    keywords = KeywordIndex(data.type_keywords)
    opt = torch.optim.AdamW([{"params": bert.parameters(), "lr": cfg.lr}, {"params": head.parameters(), "lr": cfg.head_lr}],
                            weight_decay=cfg.weight_decay)
    per_epoch = max(1, len(items) // cfg.batch)
    steps = max(1, int(cfg.epochs * per_epoch))
    t0, step, loss_avg = time.time(), 0, float("nan")
    log = (out / "tune.log").open("w")
    bert.train()
    while step < steps and time.time() - t0 < 60 * cfg.minutes:
        order = rng.permutation(len(items))
        for k in range(0, len(order) - cfg.batch + 1, cfg.batch):
            if step >= steps or time.time() - t0 >= 60 * cfg.minutes:
                break
            idx = order[k : k + cfg.batch]
            scale = min(1.0, (step + 1) / 50) * 0.5 * (1 + np.cos(np.pi * step / steps))
            for g, base in zip(opt.param_groups, (cfg.lr, cfg.head_lr), strict=True):
                g["lr"] = base * scale
            texts = [variant(data.items[items[i]].text, int(labels[i]), keywords, cfg, rng) for i in idx]
            b = tok(texts, padding=True, return_tensors="pt")
            emb = _pool(bert(**b).last_hidden_state, b["attention_mask"])
            loss = F.cross_entropy(head(emb) * LOGIT_SCALE, torch.from_numpy(labels[idx]), label_smoothing=cfg.label_smoothing)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(bert.parameters(), 1.0)
            opt.step()
            v = float(loss.detach())
            loss_avg = v if np.isnan(loss_avg) else 0.95 * loss_avg + 0.05 * v
            step += 1
            if step % log_every == 0:
                log.write(json.dumps({"step": step, "s": round(time.time() - t0, 1), "loss": round(loss_avg, 4)}) + "\n")
                log.flush()
    log.close()
    bert.save_pretrained(str(out / "hf"))
    tok.save_pretrained(str(out / "hf"))
    # The classifier itself, for the evaluation's row of what the tuned text alone reaches (numpy there).
    np.savez(out / HEAD_NPZ, weight=head.weight.detach().numpy(), bias=head.bias.detach().numpy())
    result = {"steps": step, "seconds": round(time.time() - t0, 1), "epochs": round(step / per_epoch, 2), "final_loss": loss_avg}
    (out / "tune_result.json").write_text(json.dumps(result) + "\n")
    return result


def export_text(hf_dir: Path, out_dir: Path) -> Path:
    """The tuned model as ``models/text`` holds the shared one: int8 ONNX returning the last hidden states. Its
    tokenizer is the shared model's (tuning leaves it as it was): ``inference.model_text_encoder`` loads both."""
    from onnxruntime.quantization import QuantType, quantize_dynamic
    from transformers import AutoModel

    model = AutoModel.from_pretrained(str(hf_dir)).eval()

    class Hidden(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.bert = model

        def forward(self, input_ids: Tensor, attention_mask: Tensor) -> Tensor:
            return self.bert(input_ids=input_ids, attention_mask=attention_mask).last_hidden_state

    out_dir.mkdir(parents=True, exist_ok=True)
    fp32 = out_dir / "fp32.onnx"
    ids = torch.tensor([[101, 7592, 2088, 102]], dtype=torch.int64)
    with torch.no_grad():
        torch.onnx.export(
            Hidden(), (ids, torch.ones_like(ids)), str(fp32), input_names=["input_ids", "attention_mask"],
            output_names=["hidden"], opset_version=17, dynamo=False,
            dynamic_axes={"input_ids": {0: "batch", 1: "tokens"}, "attention_mask": {0: "batch", 1: "tokens"},
                          "hidden": {0: "batch", 1: "tokens"}},
        )
    quantize_dynamic(str(fp32), str(out_dir / ONNX_NAME), weight_type=QuantType.QInt8, per_channel=True)
    fp32.unlink()
    return out_dir / ONNX_NAME
