"""The denoiser (torch; training and export only): predicts clean motion from noisy motion.

Each block runs three attentions side by side on the same normalised input (local windowed
attention, cross-attention to word-aligned text features, global self-attention), joins
their outputs along channels and restyles them with PAAN (METHOD.md 3, eqs. 17-22).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.scheduler import DDIMScheduler


def sinusoid(positions: Tensor, dim: int) -> Tensor:
    """(...,) -> (..., dim) sine/cosine features of positions or timesteps."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32, device=positions.device) / half)
    angles = positions.float()[..., None] * freqs
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1)


def preconditioning(ab: Tensor, sigma_data: float) -> tuple[Tensor, Tensor]:
    """(c_skip, c_out) with ``x0 = c_skip x_t + c_out F``: Karras et al.'s, for x_t = sqrt(ab) x0 + sqrt(1 - ab) eps.

    With sigma^2 = (1 - ab) / ab, their c_skip x_t / sqrt(ab) and c_out, written without
    dividing by ab (which reaches ~0 at the noisiest step).
    """
    sd2 = sigma_data * sigma_data
    den = 1.0 - ab + sd2 * ab
    return sd2 * ab.sqrt() / den, sigma_data * (1.0 - ab).sqrt() / den.sqrt()


class Attention(nn.Module):
    def __init__(self, dim: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.heads = heads
        self.head_dim = dim // heads
        self.scale = 1.0 / math.sqrt(dim // heads)
        self.q = nn.Linear(dim, dim)
        self.kv = nn.Linear(dim, 2 * dim)
        self.out = nn.Linear(dim, dim)
        self.dropout = dropout

    def forward(self, x: Tensor, memory: Tensor, bias: Tensor | None = None) -> Tensor:
        b, t, d = x.shape
        h, hd = self.heads, self.head_dim
        q = self.q(x).view(b, t, h, hd).transpose(1, 2)
        kv = self.kv(memory).view(b, memory.shape[1], 2, h, hd)
        k, v = kv[:, :, 0].transpose(1, 2), kv[:, :, 1].transpose(1, 2)
        scores = (q @ k.transpose(-1, -2)) * self.scale
        if bias is not None:
            scores = scores + bias
        weights = F.dropout(scores.softmax(dim=-1), self.dropout, self.training)
        return self.out((weights @ v).transpose(1, 2).reshape(b, t, d))


def channel_norm(x: Tensor, eps: float = 1e-5) -> Tensor:
    mean = x.mean(dim=-1, keepdim=True)
    var = ((x - mean) ** 2).mean(dim=-1, keepdim=True)
    return (x - mean) / torch.sqrt(var + eps)


class PAAN(nn.Module):
    """Prompt Adaptive Attention Normalisation.

    Queries: channel-normalised motion features, 1x1 conv, average-pooled over ``pool``
    frames. Keys/values: tokens an MLP makes from the prompt embedding. Weights are cosine
    similarity + 1, normalised to sum 1 (eqs. 18-19); the weighted mean ``beta`` and weighted
    std ``alpha`` of the values (eqs. 20-21) restyle the normalised features (eq. 22).
    """

    def __init__(self, channels: int, style_hidden: int, key_dim: int, tokens: int, pool: int) -> None:
        super().__init__()
        self.pool, self.tokens, self.key_dim, self.channels = pool, tokens, key_dim, channels
        self.query = nn.Conv1d(channels, key_dim, kernel_size=1)
        # The first MLP layer is shared by all blocks (Denoiser.style_mlp); this is its head.
        self.mlp = nn.Linear(style_hidden, tokens * (key_dim + channels))

    def forward(self, g: Tensor, style: Tensor) -> Tensor:
        b, t, c = g.shape
        gn = channel_norm(g)
        q = self.query(gn.transpose(1, 2)).transpose(1, 2)  # (B, T, dk)
        q = q.reshape(b, t // self.pool, self.pool, self.key_dim).mean(dim=2)  # (B, T/N, dk)
        kv = self.mlp(style).view(b, self.tokens, self.key_dim + c)
        k, v = kv[..., : self.key_dim], kv[..., self.key_dim :]
        cos = F.normalize(q, dim=-1) @ F.normalize(k, dim=-1).transpose(1, 2)  # (B, T/N, M)
        w = cos + 1.0
        w = w / (w.sum(dim=-1, keepdim=True) + 1e-6)
        beta = w @ v  # (B, T/N, C)
        alpha = torch.sqrt(torch.clamp(w @ (v * v) - beta * beta, min=0.0) + 1e-5)
        # Back to frame rate: each pooled query's statistics cover its N frames.
        beta = beta[:, :, None, :].expand(b, t // self.pool, self.pool, c).reshape(b, t, c)
        alpha = alpha[:, :, None, :].expand(b, t // self.pool, self.pool, c).reshape(b, t, c)
        return alpha * gn + beta


class Block(nn.Module):
    def __init__(self, cfg: GeneratorConfig) -> None:
        super().__init__()
        d = cfg.d_model
        self.norm = nn.LayerNorm(d)
        self.time = nn.Linear(d, d)
        self.local = Attention(d, cfg.heads, cfg.dropout)
        self.cross = Attention(d, cfg.heads, cfg.dropout)
        self.self_attn = Attention(d, cfg.heads, cfg.dropout)
        self.paan = PAAN(3 * d, d, cfg.paan_dim, cfg.style_tokens, cfg.paan_pool)
        self.merge = nn.Linear(3 * d, d)
        self.ff_norm = nn.LayerNorm(d)
        self.ff = nn.Sequential(nn.Linear(d, cfg.ff_mult * d), nn.GELU(), nn.Linear(cfg.ff_mult * d, d))
        self.drop = nn.Dropout(cfg.dropout)

    def forward(self, h: Tensor, temb: Tensor, text: Tensor, style: Tensor, local_bias: Tensor) -> Tensor:
        x = self.norm(h + self.time(temb)[:, None, :])
        g = torch.cat([self.local(x, x, local_bias), self.cross(x, text), self.self_attn(x, x)], dim=-1)
        h = h + self.drop(self.merge(self.paan(g, style)))
        return h + self.drop(self.ff(self.ff_norm(h)))


class Denoiser(nn.Module):
    """``forward(x_t, t, audio, text, seed, style, keep) -> x0``.

    Shapes: ``x_t`` (B, T, motion_dim), ``t`` (B,) int64 timesteps, ``audio`` (B, T, audio_dim),
    ``text`` (B, T, text_dim) word-aligned features, ``seed`` (B, S, motion_dim) known first
    frames, ``style`` (B, style_dim) prompt embedding, ``keep`` (B, 4) float flags for
    [audio, text, style, seed]: 0 replaces that condition by its learned "none".
    """

    # Buffers made by register_buffer in __init__, declared so that they type as tensors.
    local_bias: Tensor
    positions: Tensor
    alphas_cumprod: Tensor

    def __init__(self, cfg: GeneratorConfig) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        self.motion_in = nn.Linear(2 * cfg.motion_dim + 1, d)
        self.audio_in = nn.Sequential(
            nn.Conv1d(cfg.audio_dim, d, kernel_size=5, padding=2), nn.GELU(), nn.Conv1d(d, d, kernel_size=5, padding=2)
        )
        self.null_audio = nn.Parameter(torch.zeros(d))
        self.text_in = nn.Linear(cfg.text_dim, d)
        self.null_text = nn.Parameter(torch.zeros(d))
        self.null_style = nn.Parameter(torch.randn(cfg.style_dim) * 0.05)
        self.style_mlp = nn.Sequential(nn.Linear(cfg.style_dim, d), nn.GELU())
        self.time_mlp = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
        self.style_time = nn.Linear(d, d) if cfg.style_in_time else None
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.layers))
        self.out_norm = nn.LayerNorm(d)
        self.out = nn.Linear(d, cfg.motion_dim)
        half = cfg.local_window // 2
        idx = torch.arange(cfg.window)
        band = (idx[:, None] - idx[None, :]).abs() <= half
        self.register_buffer("local_bias", torch.where(band, 0.0, -1e4), persistent=False)
        self.register_buffer("positions", sinusoid(idx, d), persistent=False)
        ab = DDIMScheduler(cfg.train_steps, cfg.schedule).alphas_cumprod
        self.register_buffer("alphas_cumprod", torch.tensor(ab, dtype=torch.float32), persistent=False)

    def forward(self, x_t: Tensor, t: Tensor, audio: Tensor, text: Tensor, seed: Tensor, style: Tensor, keep: Tensor) -> Tensor:
        b, n, _ = x_t.shape
        s = seed.shape[1]
        k_audio, k_text, k_seed = (keep[:, i, None, None] for i in (0, 1, 3))
        seed_full = torch.cat([seed, torch.zeros(b, n - s, seed.shape[2], dtype=seed.dtype, device=seed.device)], dim=1)
        seed_flag = torch.cat([torch.ones(b, s, 1, device=x_t.device), torch.zeros(b, n - s, 1, device=x_t.device)], dim=1)
        h = self.motion_in(torch.cat([x_t, seed_full * k_seed, seed_flag * k_seed], dim=-1))
        a = self.audio_in(audio.transpose(1, 2)).transpose(1, 2)
        h = h + k_audio * a + (1 - k_audio) * self.null_audio + self.positions[:n]
        mem = k_text * self.text_in(text) + (1 - k_text) * self.null_text + self.positions[:n]
        sty = self.style_mlp(keep[:, 2:3] * style + (1 - keep[:, 2:3]) * self.null_style)
        temb = self.time_mlp(sinusoid(t, self.cfg.d_model))
        if self.style_time is not None:
            temb = temb + self.style_time(sty)
        bias = self.local_bias[:n, :n]
        for block in self.blocks:
            h = block(h, temb, mem, sty, bias)
        f = self.out(self.out_norm(h))
        if self.cfg.sigma_data <= 0:
            return f
        c_skip, c_out = preconditioning(self.alphas_cumprod[t][:, None, None], self.cfg.sigma_data)
        return c_skip * x_t + c_out * f
