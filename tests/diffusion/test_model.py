import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.diffusion.export import example_inputs  # noqa: E402
from gesticulate.diffusion.model import PAAN, Attention, Denoiser, channel_norm, preconditioning  # noqa: E402
from tests.diffusion.small import small_config  # noqa: E402


def _inputs(cfg, batch=2):
    return {k: torch.from_numpy(v) for k, v in example_inputs(cfg, batch).items()}


def test_denoiser_predicts_motion_of_the_input_shape() -> None:
    cfg = small_config()
    torch.manual_seed(0)
    out = Denoiser(cfg).eval()(**_inputs(cfg))
    assert out.shape == (2, cfg.window, cfg.motion_dim)
    assert torch.isfinite(out).all()


def test_dropped_conditions_are_ignored() -> None:
    # keep = 0 for audio, text and style: their values must not matter.
    cfg = small_config()
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    a = _inputs(cfg)
    a["keep"][:, :3] = 0
    b = dict(a, audio=torch.randn_like(a["audio"]), text=torch.randn_like(a["text"]), style=torch.randn_like(a["style"]))
    with torch.no_grad():
        torch.testing.assert_close(model(**a), model(**b))
        a["keep"][:, 0] = 1  # audio back on: now it matters
        b["keep"][:, 0] = 1
        assert (model(**a) - model(**b)).abs().max() > 1e-4


def test_style_changes_the_prediction() -> None:
    cfg = small_config()
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    a = _inputs(cfg)
    b = dict(a, style=torch.randn_like(a["style"]))
    with torch.no_grad():
        assert (model(**a) - model(**b)).abs().max() > 1e-4


def test_local_attention_sees_only_its_window() -> None:
    cfg = small_config()
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    attn = Attention(16, 4, 0.0).eval()
    x = torch.randn(1, cfg.window, 16)
    y = x.clone()
    y[:, 30:] += 5.0  # frames far from frame 0
    bias = model.local_bias
    with torch.no_grad():
        torch.testing.assert_close(attn(x, x, bias)[:, :20], attn(y, y, bias)[:, :20])
        assert (attn(x, x)[:, :20] - attn(y, y)[:, :20]).abs().max() > 1e-3


def test_paan_is_a_weighted_mean_and_std_of_the_style_values() -> None:
    torch.manual_seed(0)
    paan = PAAN(channels=12, style_hidden=8, key_dim=6, tokens=3, pool=5).eval()
    g = torch.randn(2, 20, 12)
    style = torch.randn(2, 8)
    out = paan(g, style)
    # Recompute eqs. 18-22 by hand for the first pooled segment of the first item.
    gn = channel_norm(g)
    q = paan.query(gn.transpose(1, 2)).transpose(1, 2)[0, :5].mean(0)
    kv = paan.mlp(style).view(2, 3, 6 + 12)[0]
    k, v = kv[:, :6], kv[:, 6:]
    w = torch.nn.functional.cosine_similarity(q[None], k, dim=-1) + 1
    w = w / w.sum()
    beta = (w[:, None] * v).sum(0)
    alpha = torch.sqrt((w[:, None] * (v - beta) ** 2).sum(0) + 1e-5)
    torch.testing.assert_close(out[0, :5], alpha * gn[0, :5] + beta, atol=1e-4, rtol=1e-4)
    assert np.isclose(float(w.sum().detach()), 1.0)


def test_preconditioning_keeps_x_t_when_clean_and_the_network_when_pure_noise() -> None:
    ab = torch.tensor([1.0, 0.5, 0.0])
    c_skip, c_out = preconditioning(ab, 0.7)
    torch.testing.assert_close(c_skip, torch.tensor([1.0, 0.49 * 0.5**0.5 / (0.5 + 0.49 * 0.5), 0.0]))
    torch.testing.assert_close(c_out[[0, 2]], torch.tensor([0.0, 0.7]))
    # Karras et al.'s c_skip, c_out at sigma^2 = (1 - ab) / ab = 1 for the middle one, x_t scaled by 1/sqrt(ab).
    sigma2 = 1.0
    assert float(c_skip[1]) == pytest.approx(0.49 / (sigma2 + 0.49) / 0.5**0.5)
    assert float(c_out[1]) == pytest.approx(0.7 / (sigma2 + 0.49) ** 0.5)


def test_skip_denoiser_returns_x_t_at_the_cleanest_step_and_style_reaches_the_time_embedding() -> None:
    cfg = small_config()
    cfg.sigma_data, cfg.style_in_time = 0.7, True
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    a = _inputs(cfg)
    a["t"][:] = 0
    with torch.no_grad():
        out = model(**a)
    ab0 = float(model.alphas_cumprod[0])
    c_skip, c_out = preconditioning(torch.tensor(ab0), 0.7)
    assert float(c_skip) > 0.99 and float(c_out) < 0.05
    assert (out - a["x_t"]).abs().mean() < 0.1 * a["x_t"].abs().mean()
    from dataclasses import replace

    assert model.style_time is not None and Denoiser(replace(small_config(), style_in_time=False)).style_time is None
