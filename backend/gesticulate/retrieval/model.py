"""The dual-tower encoders (torch; exported to ONNX for run time).

Speech tower: frame-aligned MiniLM word features (text, low level) and a learned
convolutional front over log-mel + prosody (audio, low level) fuse into per-frame
embeddings; a small transformer with a CLS token over the fused frames (high level) joins
the pooled MiniLM sentence embedding (the CLIP-role branch) in the segment embedding.
Motion tower: a TM2T-style 1D conv stack gives per-frame embeddings; strided convs and a
transformer layer with CLS give the segment embedding. All outputs are L2-normalised.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn
from torch.nn import functional as F

from gesticulate.retrieval.config import ModelConfig


class Attention(nn.Module):
    """Plain multi-head self-attention written out, so ONNX export sees only matmuls and softmax."""

    def __init__(self, width: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.scale = 1.0 / math.sqrt(width // heads)
        self.qkv = nn.Linear(width, 3 * width)
        self.out = nn.Linear(width, width)

    def forward(self, x: Tensor, pad: Tensor | None) -> Tensor:
        b, t, c = x.shape
        q, k, v = self.qkv(x).reshape(b, t, 3, self.heads, c // self.heads).permute(2, 0, 3, 1, 4).unbind(0)
        att = (q @ k.transpose(-1, -2)) * self.scale
        if pad is not None:
            att = att.masked_fill(pad[:, None, None, :], -1e4)
        y = att.softmax(-1) @ v
        return self.out(y.transpose(1, 2).reshape(b, t, c))


class Block(nn.Module):
    def __init__(self, width: int, heads: int) -> None:
        super().__init__()
        self.n1 = nn.LayerNorm(width)
        self.att = Attention(width, heads)
        self.n2 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(nn.Linear(width, 2 * width), nn.GELU(), nn.Linear(2 * width, width))

    def forward(self, x: Tensor, pad: Tensor | None) -> Tensor:
        x = x + self.att(self.n1(x), pad)
        return x + self.mlp(self.n2(x))


class ConvBlock(nn.Module):
    def __init__(self, width: int, kernel: int = 3) -> None:
        super().__init__()
        self.conv = nn.Conv1d(width, width, kernel, padding=kernel // 2)
        self.norm = nn.GroupNorm(1, width)

    def forward(self, x: Tensor) -> Tensor:  # (B, C, T)
        return x + F.gelu(self.norm(self.conv(x)))


class ClsTransformer(nn.Module):
    """A CLS token in front, learned positions, ``layers`` blocks; returns the CLS state."""

    def __init__(self, width: int, heads: int, layers: int, max_frames: int) -> None:
        super().__init__()
        self.cls = nn.Parameter(torch.zeros(1, 1, width))
        self.pos = nn.Parameter(torch.randn(1, max_frames + 1, width) * 0.02)
        self.blocks = nn.ModuleList([Block(width, heads) for _ in range(layers)])
        self.norm = nn.LayerNorm(width)

    def forward(self, x: Tensor, pad: Tensor | None) -> Tensor:  # x (B, T, C)
        b = x.shape[0]
        x = torch.cat([self.cls.expand(b, -1, -1), x], dim=1)
        # Positions past the table (clips longer than any training crop) share its last entry; the
        # index comes from the data so that ONNX keeps the length dynamic.
        idx = (torch.ones_like(x[0, :, 0]).cumsum(0) - 1).long().clamp(max=self.pos.shape[1] - 1)
        x = x + self.pos[0, idx][None]
        if pad is not None:
            pad = torch.cat([torch.zeros(b, 1, dtype=torch.bool, device=x.device), pad], dim=1)
        for blk in self.blocks:
            x = blk(x, pad)
        return self.norm(x[:, 0])


def log_length(x: Tensor, pad: Tensor | None) -> Tensor:
    """(B, 1) log of the clip's valid length in seconds at 30 fps, from the data so it stays dynamic in ONNX.

    The library's speech is timed to last as long as its gesture, so length tells apart
    units of one type that share example sentences.
    """
    ones = x[..., :1] * 0 + 1  # (B, T, 1)
    if pad is not None:
        ones = ones.masked_fill(pad[..., None], 0.0)
    return torch.log(ones.sum(1) / 30.0)


def _down_pad(pad: Tensor | None, n: int) -> Tensor | None:
    """The padding mask after a stride-2 conv (n frames out): a frame is padding where its first source frame is."""
    return None if pad is None else pad[:, ::2][:, :n]


class SpeechEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        w = cfg.width
        self.text_in = nn.Linear(cfg.text_dim, w)
        if cfg.use_audio:
            self.audio_in = nn.Conv1d(cfg.audio_dim, w, 5, padding=2)
            self.audio_front = nn.Sequential(ConvBlock(w, 5), ConvBlock(w, 5))
        self.fuse = nn.Sequential(nn.Conv1d(2 * w if cfg.use_audio else w, w, 3, padding=1), ConvBlock(w), ConvBlock(w))
        self.frame_out = nn.Conv1d(w, cfg.frame_dim, 1)
        self.down = nn.Conv1d(w, w, 4, stride=2, padding=1)
        self.high = ClsTransformer(w, cfg.heads, cfg.speech_layers, cfg.max_frames)
        if cfg.use_sentence:
            self.sentence = nn.Sequential(nn.Dropout(0.2), nn.Linear(cfg.text_dim, w), nn.GELU(), nn.Linear(w, w))
        self.seg_out = nn.Linear((2 * w if cfg.use_sentence else w) + 1, cfg.seg_dim)

    def forward(self, audio: Tensor, text: Tensor, sentence: Tensor, pad: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """audio (B, T, 44), text (B, T, 384), sentence (B, 384) -> frames (B, T, frame_dim), segment (B, seg_dim)."""
        parts = [self.text_in(text).transpose(1, 2)]
        if self.cfg.use_audio:
            parts.append(self.audio_front(self.audio_in(audio.transpose(1, 2))))
        h = self.fuse(torch.cat(parts, dim=1))
        if pad is not None:
            h = h.masked_fill(pad[:, None, :], 0.0)
        frames = F.normalize(self.frame_out(h).transpose(1, 2), dim=-1)
        d = self.down(h).transpose(1, 2)
        cls = self.high(d, _down_pad(pad, d.shape[1]))
        if self.cfg.use_sentence:
            cls = torch.cat([cls, self.sentence(sentence)], dim=-1)
        cls = torch.cat([cls, log_length(text, pad)], dim=-1)
        return frames, F.normalize(self.seg_out(cls), dim=-1)


class MotionEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        w = cfg.width
        d_in = cfg.motion_pca or cfg.motion_dim
        self.low_in = nn.Conv1d(d_in, w, 3, padding=1)
        self.low = nn.Sequential(*[ConvBlock(w) for _ in range(cfg.motion_low_layers - 1)])
        self.frame_out = nn.Conv1d(w, cfg.frame_dim, 1)
        self.high_in = nn.Conv1d(d_in, w, 3, padding=1)
        self.high_convs = nn.Sequential(
            nn.Conv1d(w, w, 4, stride=2, padding=1), *[ConvBlock(w) for _ in range(cfg.motion_high_convs - 2)]
        )
        self.high = ClsTransformer(w, cfg.heads, 1, cfg.max_frames)
        self.seg_out = nn.Linear(w + 1, cfg.seg_dim)

    def forward(self, motion: Tensor, pad: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """motion (B, T, D) -> frames (B, T, frame_dim), segment (B, seg_dim)."""
        x = motion.transpose(1, 2)
        if pad is not None:
            x = x.masked_fill(pad[:, None, :], 0.0)
        frames = F.normalize(self.frame_out(self.low(self.low_in(x))).transpose(1, 2), dim=-1)
        h = self.high_convs(F.gelu(self.high_in(x)))
        seg = self.high(h.transpose(1, 2), _down_pad(pad, h.shape[2]))
        return frames, F.normalize(self.seg_out(torch.cat([seg, log_length(motion, pad)], dim=-1)), dim=-1)


class RetrievalModel(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.speech = SpeechEncoder(cfg)
        self.motion = MotionEncoder(cfg)
