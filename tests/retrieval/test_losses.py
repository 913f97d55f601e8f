import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.retrieval.config import LossConfig  # noqa: E402
from gesticulate.retrieval.losses import (  # noqa: E402
    ema_update,
    frame_infonce,
    frame_logits,
    frame_masks,
    segment_infonce,
    segment_logits,
    soft_kl,
    total_loss,
)


def _unit(x):
    return torch.nn.functional.normalize(x, dim=-1)


def test_frame_masks_follow_eq3_windows() -> None:
    valid = torch.ones(1, 60, dtype=torch.bool)
    valid[0, 56:] = False
    pos, cand = frame_masks(valid, 5, 25)
    assert pos[0, 28].sum() == 11 and cand[0, 28].sum() == 51
    assert pos[0, 28, 33] and not pos[0, 28, 34] and cand[0, 28, 53] and not cand[0, 28, 54]
    assert not cand[0, 54, 56]  # padding is never a candidate
    assert not pos[0, 57].any()


def test_frame_infonce_prefers_aligned_frames_over_shifted() -> None:
    g = torch.Generator().manual_seed(0)
    m = _unit(torch.randn(2, 80, 16, generator=g))
    valid = torch.ones(2, 80, dtype=torch.bool)
    pos, cand = frame_masks(valid, 5, 25)
    aligned = frame_infonce(frame_logits(m, m, 0.07), pos, cand, valid.float())
    shifted = frame_infonce(frame_logits(torch.roll(m, 15, dims=1), m, 0.07), pos, cand, valid.float())
    assert aligned < 0.5 * shifted


def test_segment_infonce_is_log_batch_for_uninformative_and_small_for_matched() -> None:
    b = 8
    same = _unit(torch.ones(b, 4))
    assert float(segment_infonce(segment_logits(same, same, 0.07))) == pytest.approx(np.log(b), rel=1e-5)
    eye = torch.eye(b)
    assert float(segment_infonce(segment_logits(eye, eye, 0.07))) < 1e-3


def test_kl_is_zero_for_identical_teacher_and_positive_otherwise() -> None:
    s = torch.randn(4, 6)
    assert float(soft_kl(s, s)) == pytest.approx(0.0, abs=1e-6)
    assert float(soft_kl(s, torch.randn(4, 6))) > 0.0


def test_total_loss_combines_levels_as_eqs_4_to_8() -> None:
    g = torch.Generator().manual_seed(1)
    sf, mf = _unit(torch.randn(4, 40, 8, generator=g)), _unit(torch.randn(4, 40, 8, generator=g))
    ss, ms = _unit(torch.randn(4, 8, generator=g)), _unit(torch.randn(4, 8, generator=g))
    teacher = tuple(_unit(x + 0.3 * torch.randn(x.shape, generator=g)) for x in (sf, ss, mf, ms))
    valid = torch.ones(4, 40, dtype=torch.bool)
    cfg = LossConfig()
    p = total_loss(cfg, sf, ss, mf, ms, valid, teacher)
    nce = cfg.lam * p.seg + (1 - cfg.lam) * p.frame
    seg_mod = cfg.lam1 * p.seg + (1 - cfg.lam1) * p.kl_seg
    frame_mod = cfg.lam2 * p.frame + (1 - cfg.lam2) * p.kl_frame
    mod = cfg.lam3 * frame_mod + (1 - cfg.lam3) * seg_mod
    assert float(p.total) == pytest.approx(float(cfg.lam4 * nce + (1 - cfg.lam4) * mod), rel=1e-6)
    assert float(p.kl_seg) > 0 and float(p.kl_frame) > 0
    # Ablations: no distillation leaves eq. 4; no frame level leaves the segment term alone.
    nd = total_loss(LossConfig(distill=False), sf, ss, mf, ms, valid, teacher)
    assert float(nd.total) == pytest.approx(float(nce), rel=1e-6)
    nf = total_loss(LossConfig(frame_level=False, distill=False), sf, ss, mf, ms, valid, teacher)
    assert float(nf.total) == pytest.approx(float(p.seg), rel=1e-6) and float(nf.frame) == 0.0


def test_ema_moves_teacher_towards_student() -> None:
    s, t = torch.nn.Linear(3, 3), torch.nn.Linear(3, 3)
    before = float((t.weight - s.weight).detach().abs().sum())
    ema_update(t, s, 0.9)
    assert float((t.weight - s.weight).detach().abs().sum()) == pytest.approx(0.9 * before, rel=1e-5)


def test_same_type_units_are_soft_positives() -> None:
    from gesticulate.retrieval.losses import segment_targets

    types = torch.tensor([0, 0, 1, 2])
    t = segment_targets(types, 4, 0.5)
    assert torch.allclose(t.sum(-1), torch.ones(4))
    assert t[0, 0] == pytest.approx(2 / 3) and t[0, 1] == pytest.approx(1 / 3) and t[0, 2] == 0 and t[2, 2] == 1
    assert torch.equal(segment_targets(types, 4, 0.0), torch.eye(4))
    # Two units of one type speaking the same sentence: exact-unit InfoNCE prefers a speech embedding that singles
    # out its own unit; with the type's units as equal positives, one that sits between both is better.
    m = _unit(torch.tensor([[1.0, 0.3], [1.0, -0.3], [-1.0, 1.0], [-1.0, -1.0]]))
    between, single = m.clone(), m.clone()
    between[:2] = _unit(torch.tensor([[1.0, 0.0], [1.0, 0.0]]))
    single[:2] = m[:2]
    even = segment_targets(types, 4, 1.0)
    loss = {(k, n): float(segment_infonce(segment_logits(s, m, 0.1), t))
            for k, s in (("between", between), ("single", single)) for n, t in (("hard", None), ("soft", even))}
    assert loss["single", "hard"] < loss["between", "hard"] and loss["between", "soft"] < loss["single", "soft"]


def test_bank_loss_counts_every_unit_and_its_type() -> None:
    from gesticulate.retrieval.losses import bank_infonce

    bank = _unit(torch.tensor([[1.0, 0.0], [0.9, 0.1], [0.0, 1.0], [-1.0, 0.0]]))
    bank_types = torch.tensor([0, 0, 1, 2])
    units = torch.tensor([0, 2])
    right = bank[units]
    wrong = bank[torch.tensor([3, 0])]
    args = (bank, units, bank_types, 0.1, 0.5)
    assert float(bank_infonce(right, *args)) < float(bank_infonce(wrong, *args))
    # With the type's other unit as a full positive, a query between the two beats one on its own unit; not without.
    between, single, one = _unit(bank[:1] + bank[1:2]), bank[:1], torch.tensor([0])

    def loss(q: torch.Tensor, w: float) -> float:
        return float(bank_infonce(q, bank, one, bank_types, 0.05, w))

    assert loss(between, 1.0) < loss(single, 1.0) and loss(single, 0.0) < loss(between, 0.0)


def test_neutral_speech_targets_the_null_point_and_gestures_push_it_away() -> None:
    from gesticulate.retrieval.losses import bank_infonce

    bank = torch.nn.functional.normalize(torch.eye(4)[:3], dim=-1)
    bank_types = torch.tensor([0, 0, 1])
    null = torch.nn.functional.normalize(torch.tensor([0.0, 0.0, 0.0, 1.0]), dim=-1)
    neutral_near, neutral_far = null[None], bank[:1]
    none = torch.tensor([-1])
    assert float(bank_infonce(neutral_near, bank, none, bank_types, 0.1, 0.5, null)) < \
        float(bank_infonce(neutral_far, bank, none, bank_types, 0.1, 0.5, null))
    one = torch.tensor([2])
    assert float(bank_infonce(bank[2:3], bank, one, bank_types, 0.1, 0.5, null)) < \
        float(bank_infonce(null[None], bank, one, bank_types, 0.1, 0.5, null))
