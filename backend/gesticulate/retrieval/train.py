"""Training of the retrieval encoders (torch), bounded by steps and wall-clock minutes."""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from gesticulate.retrieval.batches import Batch, MotionStats, make_batch, unique_unit_batches
from gesticulate.retrieval.config import RetrievalConfig
from gesticulate.retrieval.data import RetrievalData
from gesticulate.retrieval.losses import bank_infonce, ema_update, total_loss
from gesticulate.retrieval.model import RetrievalModel

CHECKPOINT = "checkpoint.pt"
CONFIG = "config.json"


@dataclass
class TrainResult:
    steps: int
    seconds: float
    final_loss: float
    folder: Path


def _tensors(b: Batch) -> tuple[torch.Tensor, ...]:
    return (torch.from_numpy(b.audio), torch.from_numpy(b.text), torch.from_numpy(b.sentence),
            torch.from_numpy(b.motion), torch.from_numpy(b.valid))


def _encode(model: RetrievalModel, audio: torch.Tensor, text: torch.Tensor, sentence: torch.Tensor, motion: torch.Tensor,
            valid: torch.Tensor) -> tuple[torch.Tensor, ...]:
    pad = ~valid
    s_frames, s_seg = model.speech(audio, text, sentence, pad)
    m_frames, m_seg = model.motion(motion, pad)
    return s_frames, s_seg, m_frames, m_seg


def train(cfg: RetrievalConfig, data: RetrievalData, out: Path, log_every: int = 50) -> TrainResult:
    tc = cfg.train
    torch.manual_seed(tc.seed)
    torch.set_num_threads(tc.threads)
    rng = np.random.default_rng(tc.seed)
    out.mkdir(parents=True, exist_ok=True)
    cfg.save(out / CONFIG)
    train_items = [i for i, it in enumerate(data.items) if it.split == "train"]
    stats = MotionStats.of(data.motion, cfg.model.motion_pca)
    model = RetrievalModel(cfg.model)
    teacher = copy.deepcopy(model).requires_grad_(False) if cfg.loss.distill else None
    bank_types = torch.from_numpy(data.type_of)
    bank = _motion_bank(teacher if teacher is not None else model, data, stats) if cfg.loss.bank > 0 else None
    opt = torch.optim.AdamW(model.parameters(), lr=tc.lr, weight_decay=tc.weight_decay)
    deadline = time.time() + 60 * tc.minutes
    t0 = time.time()
    step, loss_avg = 0, float("nan")
    log = (out / "train.log").open("w")
    while step < tc.max_steps and time.time() < deadline:
        for items in unique_unit_batches(data, train_items, tc.batch, rng):
            if step >= tc.max_steps or time.time() >= deadline:
                break
            # Cosine decay over the step budget, after a short warm-up.
            frac = max(step / tc.max_steps, (time.time() - t0) / (60 * tc.minutes))
            lr = tc.lr * min(1.0, (step + 1) / 100) * 0.5 * (1 + np.cos(np.pi * min(frac, 1.0)))
            for g in opt.param_groups:
                g["lr"] = lr
            b = make_batch(data, items, stats, rng, tc.augment, tc.crop)
            x = _tensors(b)
            model.train()
            enc = _encode(model, *x)
            tenc = None
            if teacher is not None:
                with torch.no_grad():
                    tenc = _encode(teacher, *x)
            units = torch.from_numpy(b.units)
            parts = total_loss(cfg.loss, *enc, x[4], tenc, torch.from_numpy(b.types))
            loss, l_bank = parts.total, None
            if bank is not None:
                bank[units] = (tenc if tenc is not None else enc)[3].detach()
                l_bank = bank_infonce(enc[1], bank, units, bank_types, cfg.loss.tau, cfg.loss.type_positive)
                loss = loss + cfg.loss.bank * l_bank
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            if teacher is not None:
                ema_update(teacher, model, cfg.loss.momentum)
            v = float(loss.detach())
            loss_avg = v if np.isnan(loss_avg) else 0.95 * loss_avg + 0.05 * v
            step += 1
            if step % log_every == 0:
                rec = {"step": step, "s": round(time.time() - t0, 1), "loss": round(loss_avg, 4), "lr": round(lr, 6)}
                rec |= {k: round(float(getattr(parts, k).detach()), 4) for k in ("seg", "frame", "kl_seg", "kl_frame")}
                if l_bank is not None:
                    rec["bank"] = round(float(l_bank.detach()), 4)
                log.write(json.dumps(rec) + "\n")
                log.flush()
    seconds = time.time() - t0
    # The teacher is the smoother model (ALBEF keeps the student; on this small set the EMA evaluates
    # no worse), but the student is what the losses trained directly: keep the student.
    torch.save({"model": model.state_dict(), "motion_mean": stats.mean, "motion_std": stats.std, "motion_basis": stats.basis,
                "steps": step, "seconds": seconds}, out / CHECKPOINT)
    (out / "result.json").write_text(json.dumps({"steps": step, "seconds": round(seconds, 1), "final_loss": loss_avg}) + "\n")
    log.close()
    return TrainResult(step, seconds, loss_avg, out)


@torch.no_grad()
def _motion_bank(model: RetrievalModel, data: RetrievalData, stats: MotionStats) -> torch.Tensor:
    """(units, seg_dim) segment embeddings of every unit's whole motion; batches then refresh their rows."""
    model.eval()
    return torch.cat([model.motion(torch.from_numpy(stats.apply(m))[None])[1] for m in data.motion])


def load_model(folder: Path) -> tuple[RetrievalConfig, RetrievalModel, MotionStats]:
    cfg = RetrievalConfig.load(folder / CONFIG)
    ck = torch.load(folder / CHECKPOINT, weights_only=False)
    model = RetrievalModel(cfg.model)
    model.load_state_dict(ck["model"])
    model.eval()
    basis = ck.get("motion_basis")
    return cfg, model, MotionStats(np.asarray(ck["motion_mean"]), np.asarray(ck["motion_std"]),
                                   None if basis is None else np.asarray(basis))
