"""The paper's retrieval losses (eqs. 2-8) with an EMA momentum teacher (after ALBEF)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor
from torch.nn import functional as F

from gesticulate.retrieval.config import LossConfig

NEG = -1e4  # stands in for -inf in masked logits (finite so that empty rows stay NaN-free)


def segment_logits(speech: Tensor, motion: Tensor, tau: float) -> Tensor:
    return speech @ motion.T / tau


def segment_targets(types: Tensor | None, n: int, type_positive: float) -> Tensor:
    """(n, n) target distributions of eq. 2: the matching pair, plus other units of the same type with weight
    ``type_positive`` (soft positives), each row normalised."""
    eye = torch.eye(n)
    if types is None or type_positive <= 0:
        return eye
    same = (types[:, None] == types[None, :]).float() - eye
    t = eye + type_positive * same
    return t / t.sum(-1, keepdim=True)


def segment_infonce(logits: Tensor, targets: Tensor | None = None) -> Tensor:
    """Eq. 2, symmetric: the matching pair against the rest of the batch, both ways (soft targets where given)."""
    if targets is None:
        target = torch.arange(len(logits), device=logits.device)
        return 0.5 * (F.cross_entropy(logits, target) + F.cross_entropy(logits.T, target))
    return 0.5 * (F.cross_entropy(logits, targets) + F.cross_entropy(logits.T, targets.T))


def bank_infonce(speech: Tensor, bank: Tensor, units: Tensor, bank_types: Tensor, tau: float, type_positive: float,
                 null: Tensor | None = None) -> Tensor:
    """Speech segments against the momentum encoder's embeddings of every library unit (a MoCo/ALBEF-style bank):
    the batch alone holds a few of the types, the bank all of them. Soft targets as ``segment_targets``.
    With ``null`` (the no-gesture point) as one more row, a unit index of -1 targets it (neutral speech), and
    every gesture clip has it as a negative."""
    if null is not None:
        bank = torch.cat([bank, null[None]])
        bank_types = torch.cat([bank_types, bank_types.new_full((1,), -1)])
        units = torch.where(units < 0, len(bank) - 1, units)
    lg = speech @ bank.T / tau  # (B, units [+ 1])
    eye = F.one_hot(units, len(bank)).float()
    same = (bank_types[units][:, None] == bank_types[None, :]).float() - eye
    t = eye + max(type_positive, 0.0) * same
    return F.cross_entropy(lg, t / t.sum(-1, keepdim=True))


def frame_masks(valid: Tensor, pos_window: int, neg_window: int) -> tuple[Tensor, Tensor]:
    """(B, T, T) positive and candidate (positive or negative) masks for speech frame i against motion frame j."""
    t = valid.shape[1]
    d = (torch.arange(t, device=valid.device)[None, :] - torch.arange(t, device=valid.device)[:, None]).abs()
    both = valid[:, :, None] & valid[:, None, :]
    return both & (d <= pos_window)[None], both & (d <= neg_window)[None]


def frame_logits(speech: Tensor, motion: Tensor, tau: float) -> Tensor:
    return speech @ motion.transpose(1, 2) / tau  # (B, T, T)


def frame_infonce(logits: Tensor, pos: Tensor, cand: Tensor, valid: Tensor) -> Tensor:
    """Eq. 3: -log(sum over positives / sum over positives and negatives), per valid frame, both directions."""

    def one(lg: Tensor, p: Tensor, c: Tensor) -> Tensor:
        num = torch.logsumexp(lg.masked_fill(~p, NEG), dim=-1)
        den = torch.logsumexp(lg.masked_fill(~c, NEG), dim=-1)
        return ((den - num) * valid).sum() / valid.sum().clamp(min=1)

    return 0.5 * (one(logits, pos, cand) + one(logits.transpose(1, 2), pos.transpose(1, 2), cand.transpose(1, 2)))


def soft_kl(student: Tensor, teacher: Tensor, cand: Tensor | None = None, valid: Tensor | None = None) -> Tensor:
    """KL(q_teacher || q_student) over the last axis, restricted to ``cand`` where given."""
    if cand is not None:
        student = student.masked_fill(~cand, NEG)
        teacher = teacher.masked_fill(~cand, NEG)
    log_s = F.log_softmax(student, dim=-1)
    q_t = F.softmax(teacher, dim=-1)
    kl = (q_t * (torch.log(q_t.clamp(min=1e-12)) - log_s)).sum(-1)
    if cand is not None:
        kl = kl * cand.any(-1)
    if valid is None:
        return kl.mean()
    return (kl * valid).sum() / valid.sum().clamp(min=1)


@dataclass
class LossParts:
    total: Tensor
    seg: Tensor
    frame: Tensor
    kl_seg: Tensor
    kl_frame: Tensor


def total_loss(
    cfg: LossConfig,
    s_frames: Tensor, s_seg: Tensor, m_frames: Tensor, m_seg: Tensor, valid: Tensor,
    teacher: tuple[Tensor, Tensor, Tensor, Tensor] | None = None, types: Tensor | None = None,
) -> LossParts:
    """Eqs. 2-8. ``teacher`` is the momentum encoders' (s_frames, s_seg, m_frames, m_seg), without gradient;
    ``types`` (B,) the batch's gesture types, for the soft same-type positives of the segment loss."""
    seg_lg = segment_logits(s_seg, m_seg, cfg.tau)
    l_seg = segment_infonce(seg_lg, segment_targets(types, len(seg_lg), cfg.type_positive))
    zero = s_seg.new_zeros(())
    if cfg.frame_level:
        pos, cand = frame_masks(valid, cfg.pos_window, cfg.neg_window)
        fr_lg = frame_logits(s_frames, m_frames, cfg.tau)
        l_frame = frame_infonce(fr_lg, pos, cand, valid.float())
        lam = cfg.lam
    else:
        l_frame, lam = zero, 1.0
    l_nce = lam * l_seg + (1 - lam) * l_frame  # eq. 4
    if not cfg.distill or teacher is None:
        return LossParts(l_nce, l_seg, l_frame, zero, zero)
    ts_frames, ts_seg, tm_frames, tm_seg = teacher
    t_seg_lg = segment_logits(ts_seg, tm_seg, cfg.tau)
    kl_seg = 0.5 * (soft_kl(seg_lg, t_seg_lg) + soft_kl(seg_lg.T, t_seg_lg.T))
    l_seg_mod = cfg.lam1 * l_seg + (1 - cfg.lam1) * kl_seg  # eq. 5
    if cfg.frame_level:
        t_fr_lg = frame_logits(ts_frames, tm_frames, cfg.tau)
        kl_frame = soft_kl(fr_lg, t_fr_lg, cand, valid.float())
        l_frame_mod = cfg.lam2 * l_frame + (1 - cfg.lam2) * kl_frame  # eq. 6
        l_mod = cfg.lam3 * l_frame_mod + (1 - cfg.lam3) * l_seg_mod  # eq. 7
    else:
        kl_frame, l_mod = zero, l_seg_mod
    return LossParts(cfg.lam4 * l_nce + (1 - cfg.lam4) * l_mod, l_seg, l_frame, kl_seg, kl_frame)  # eq. 8


@torch.no_grad()
def ema_update(teacher: torch.nn.Module, student: torch.nn.Module, momentum: float) -> None:
    for pt, ps in zip(teacher.parameters(), student.parameters(), strict=True):
        pt.mul_(momentum).add_(ps.detach(), alpha=1 - momentum)
