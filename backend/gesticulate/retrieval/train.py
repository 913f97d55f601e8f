"""Training of the retrieval encoders (torch), bounded by steps and wall-clock minutes.

Each step: a batch of gesture clips, each paired with a unit of its type (eqs. 2-8 and the unit
bank with the no-gesture point as a negative), and a batch of neutral clips trained onto the
no-gesture point against the bank. A checkpoint is written every few minutes and a run resumes
from it (``resume``), so a training interrupted on the shared CPU loses little.
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from gesticulate.retrieval.batches import Batch, MotionStats, make_batch, type_batches
from gesticulate.retrieval.config import RetrievalConfig
from gesticulate.retrieval.data import NULL, RetrievalData, with_model_text
from gesticulate.retrieval.inference import KeywordIndex
from gesticulate.retrieval.losses import bank_infonce, ema_update, total_loss
from gesticulate.retrieval.model import RetrievalModel

CHECKPOINT = "checkpoint.pt"
STATE = "state.pt"  # optimiser, teacher and step, for resuming
CONFIG = "config.json"
SAVE_EVERY_S = 180.0


@dataclass
class TrainResult:
    steps: int
    seconds: float
    final_loss: float
    folder: Path


def _tensors(b: Batch) -> tuple[torch.Tensor, ...]:
    """audio, text, sentence, motion, valid, keywords, then the speech rows' padding mask and, for speech read in
    context, the index of each motion frame's speech frame (else an empty tensor)."""
    speech_pad = ~torch.from_numpy(b.valid if b.speech_valid is None else b.speech_valid)
    at = torch.zeros(0, dtype=torch.long)
    if b.offset is not None:
        at = torch.from_numpy(b.offset)[:, None] + torch.arange(b.motion.shape[1])[None, :]
        at = at.clamp(max=b.audio.shape[1] - 1)
    return (torch.from_numpy(b.audio), torch.from_numpy(b.text), torch.from_numpy(b.sentence),
            torch.from_numpy(b.motion), torch.from_numpy(b.valid), torch.from_numpy(b.keywords), speech_pad, at)


def _encode(model: RetrievalModel, x: tuple[torch.Tensor, ...],
            own: tuple[torch.Tensor, ...]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Frames from the speech stretched to its unit (``x``; read where the clip lies when it is in context),
    the segment from the speech at its own length (``own``)."""
    s_frames, _ = model.speech(x[0], x[1], x[2], x[6], x[5])
    if x[7].numel():
        s_frames = torch.gather(s_frames, 1, x[7][:, :, None].expand(-1, -1, s_frames.shape[2]))
    _, s_seg = model.speech(own[0], own[1], own[2], ~own[4], own[5])
    m_frames, m_seg = model.motion(x[3], ~x[4])
    return s_frames, s_seg, m_frames, m_seg


def keyword_index(cfg: RetrievalConfig, data: RetrievalData) -> KeywordIndex:
    return KeywordIndex(data.type_keywords if cfg.model.n_keywords else [])


def train(cfg: RetrievalConfig, data: RetrievalData, out: Path, log_every: int = 50, resume: bool = False,
          init: Path | None = None) -> TrainResult:
    """Train into ``out`` (its tuned MiniLM in ``out/text``, if any, gives the text features); ``resume`` continues
    from ``out``'s last checkpoint, else ``init`` (a run folder of the same architecture) gives the first weights."""
    tc = cfg.train
    data = with_model_text(data, out)
    torch.manual_seed(tc.seed)
    torch.set_num_threads(tc.threads)
    rng = np.random.default_rng(tc.seed)
    out.mkdir(parents=True, exist_ok=True)
    cfg.save(out / CONFIG)
    train_items = [i for i, it in enumerate(data.items) if it.split == "train" and it.type != NULL]
    neutral_items = [i for i, it in enumerate(data.items) if it.split == "train" and it.type == NULL]
    context_pool = [i for i, it in enumerate(data.items) if it.split == "train"]  # speech said around a clip
    stats = MotionStats.of(data.motion, cfg.model.motion_pca)
    keywords = keyword_index(cfg, data)
    motions = [stats.apply(m) for m in data.motion]
    model = RetrievalModel(cfg.model)
    if init is not None and not (resume and (out / STATE).is_file()):
        model.load_state_dict(torch.load(init / CHECKPOINT, weights_only=False)["model"])
    teacher = copy.deepcopy(model).requires_grad_(False) if cfg.loss.distill else None
    opt = torch.optim.AdamW(model.parameters(), lr=tc.lr, weight_decay=tc.weight_decay)
    step, spent = 0, 0.0
    if resume and (out / STATE).is_file():
        st = torch.load(out / STATE, weights_only=False)
        model.load_state_dict(st["model"])
        opt.load_state_dict(st["opt"])
        if teacher is not None and st.get("teacher") is not None:
            teacher.load_state_dict(st["teacher"])
        step, spent = int(st["step"]), float(st["seconds"])
        rng = np.random.default_rng(tc.seed + step)
    bank_types = torch.from_numpy(data.type_of)
    bank = _motion_bank(teacher if teacher is not None else model, data, stats) if cfg.loss.bank > 0 else None
    budget = 60 * tc.minutes
    t0 = time.time() - spent
    last_save = time.time()
    loss_avg = float("nan")
    log = (out / "train.log").open("a" if resume else "w")
    while step < tc.max_steps and time.time() - t0 < budget:
        for items in type_batches(data, train_items, tc.batch, rng):
            if step >= tc.max_steps or time.time() - t0 >= budget:
                break
            # Cosine decay over the step budget, after a short warm-up.
            frac = max(step / tc.max_steps, (time.time() - t0) / budget)
            lr = tc.lr * min(1.0, (step + 1) / 100) * 0.5 * (1 + np.cos(np.pi * min(frac, 1.0)))
            for g in opt.param_groups:
                g["lr"] = lr
            b = make_batch(data, items, stats, keywords, rng, tc.augment, tc.crop, motions, context_pool=context_pool)
            x = _tensors(b)
            own = _tensors(make_batch(data, items, stats, keywords, rng, tc.augment, tc.crop, motions, b.units.tolist(),
                                      stretch=False))
            model.train()
            enc = _encode(model, x, own)
            tenc = None
            if teacher is not None:
                with torch.no_grad():
                    tenc = _encode(teacher, x, own)
            units = torch.from_numpy(b.units)
            parts = total_loss(cfg.loss, enc[0], enc[1], enc[2], enc[3], x[4], tenc, torch.from_numpy(b.types))
            loss, l_bank, l_null = parts.total, None, None
            null = model.null_point()
            if bank is not None:
                bank[units] = (tenc if tenc is not None else enc)[3].detach()
                l_bank = bank_infonce(enc[1], bank, units, bank_types, cfg.loss.tau, cfg.loss.type_positive, null)
                loss = loss + cfg.loss.bank * l_bank
                if neutral_items and cfg.loss.neutral > 0:
                    pick = rng.choice(neutral_items, size=min(tc.neutral_batch, len(neutral_items)), replace=False).tolist()
                    nb = _tensors(make_batch(data, pick, stats, keywords, rng, tc.augment, tc.crop, motions, stretch=False))
                    _, n_seg = model.speech(nb[0], nb[1], nb[2], ~nb[4], nb[5])
                    none = torch.full((len(pick),), -1, dtype=torch.long)
                    l_null = bank_infonce(n_seg, bank, none, bank_types, cfg.loss.tau, cfg.loss.type_positive, null)
                    loss = loss + cfg.loss.neutral * l_null
            if cfg.model.n_types and cfg.loss.types > 0:
                loss = loss + cfg.loss.types * _type_loss(model, enc[1], enc[3], b.types, bank_types[units], cfg.loss.tau)
                if l_null is not None:
                    loss = loss + cfg.loss.types * cfg.loss.neutral * _type_loss(
                        model, n_seg, None, np.full(len(pick), cfg.model.n_types), None, cfg.loss.tau)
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
                for name, val in (("bank", l_bank), ("null", l_null)):
                    if val is not None:
                        rec[name] = round(float(val.detach()), 4)
                log.write(json.dumps(rec) + "\n")
                log.flush()
            if time.time() - last_save > SAVE_EVERY_S:
                _save(out, model, teacher, opt, stats, step, time.time() - t0)
                last_save = time.time()
    seconds = time.time() - t0
    # The student is what the losses trained directly: keep the student (the teacher only distils).
    _save(out, model, teacher, opt, stats, step, seconds)
    (out / "result.json").write_text(json.dumps({"steps": step, "seconds": round(seconds, 1), "final_loss": loss_avg}) + "\n")
    log.close()
    return TrainResult(step, seconds, loss_avg, out)


def _type_loss(model: RetrievalModel, s_seg: torch.Tensor, m_seg: torch.Tensor | None, labels: np.ndarray,
               unit_types: torch.Tensor | None, tau: float) -> torch.Tensor:
    """Speech segments classified among the type points and the no-gesture point (label ``n_types``), and unit
    motions among the type points."""
    points = model.type_points()
    lab = torch.from_numpy(np.asarray(labels, dtype=np.int64))
    logits = torch.cat([s_seg @ points.T, (s_seg @ model.null_point())[:, None]], dim=1) / tau
    loss = torch.nn.functional.cross_entropy(logits, lab)
    if m_seg is not None and unit_types is not None:
        loss = loss + torch.nn.functional.cross_entropy(m_seg @ points.T / tau, unit_types)
    return loss


def _save(out: Path, model: RetrievalModel, teacher: RetrievalModel | None, opt: torch.optim.Optimizer, stats: MotionStats,
          step: int, seconds: float) -> None:
    torch.save({"model": model.state_dict(), "motion_mean": stats.mean, "motion_std": stats.std, "motion_basis": stats.basis,
                "steps": step, "seconds": seconds}, out / CHECKPOINT)
    torch.save({"model": model.state_dict(), "opt": opt.state_dict(),
                "teacher": None if teacher is None else teacher.state_dict(), "step": step, "seconds": seconds}, out / STATE)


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
