"""The dual-tower encoders (torch; exported to ONNX for run time).

Speech tower: frame-aligned MiniLM word features (text, low level) and a learned
convolutional front over log-mel + prosody (audio, low level) fuse into per-frame
embeddings; a small transformer with a CLS token over the fused frames (high level) joins
the pooled MiniLM sentence embedding (the CLIP-role branch) in the segment embedding, with
a word head (which word of the window carries a gesture's meaning: an MLP per word, max over
the window) and, where configured, which types' keywords the window mentions. A learned
``null`` point in the segment space stands for "no gesture" (neutral speech is trained onto it).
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


class TimeFeatures(nn.Module):
    """Sinusoids of the time since the clip's start and until its end, plus the fraction elapsed, per frame.

    The library's speech was synthesised on its own and only timed to last as long as its gesture, so the
    one thing a speech frame and a motion frame of a pair share is where in the clip they fall; convolutions
    alone see that only near the edges. Computed from the data so that ONNX keeps the length dynamic.
    """

    omega: Tensor

    def __init__(self, periods: tuple[float, ...], width: int) -> None:
        super().__init__()
        self.register_buffer("omega", 2 * math.pi / torch.tensor(periods, dtype=torch.float32))
        self.proj = nn.Conv1d(4 * len(periods) + 1, width, 1)

    def forward(self, x: Tensor, pad: Tensor | None) -> Tensor:  # x (B, T, C) -> (B, width, T)
        ones = x[..., :1] * 0 + 1
        if pad is not None:
            ones = ones.masked_fill(pad[..., None], 0.0)
        idx = ones.cumsum(1) - 1  # (B, T, 1) frame index; padding repeats the last valid one
        n = ones.sum(1, keepdim=True)
        t, r = idx / 30.0, (n - 1 - idx) / 30.0
        f = torch.cat([torch.sin(t * self.omega), torch.cos(t * self.omega), torch.sin(r * self.omega),
                       torch.cos(r * self.omega), idx / n.clamp(min=1)], dim=-1)
        return self.proj(f.transpose(1, 2))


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
        self.time = TimeFeatures(cfg.time_periods, w) if cfg.time_periods else None
        self.frame_head = ConvBlock(w)
        self.frame_out = nn.Conv1d(w, cfg.frame_dim, 1)
        # Segment level: a sum of linear heads. The text heads stay linear on MiniLM's own spaces because about
        # three training sentences per type are far too few to learn a non-linear text map that carries over to
        # new sentences (an MLP there mapped every unseen sentence to one spot).
        # Max over frames: which words were said, wherever. An MLP per word: with >= 30 sentences per type it
        # carries over to new sentences (a probe: 54 % against 50 % for a linear head on held-out sentences).
        self.words = (nn.Sequential(nn.Linear(cfg.text_dim, cfg.word_hidden), nn.GELU(), nn.Dropout(0.3),
                                    nn.Linear(cfg.word_hidden, cfg.seg_dim)) if cfg.word_hidden else
                      nn.Linear(cfg.text_dim, cfg.seg_dim))
        if cfg.n_keywords:  # which types' keywords the window mentions (0/1 each)
            self.keywords = nn.Linear(cfg.n_keywords, cfg.seg_dim)
        if cfg.use_audio:  # audio high level: a transformer with CLS over the audio front (Wav2Vec2's role)
            self.down = nn.Conv1d(w, w, 4, stride=2, padding=1)
            self.high = ClsTransformer(w, cfg.heads, cfg.speech_layers, cfg.max_frames)
            self.audio_out = nn.Linear(w, cfg.seg_dim)
        if cfg.use_sentence:  # the CLIP-role branch
            self.sentence = nn.Sequential(nn.Dropout(0.3), nn.Linear(cfg.text_dim, cfg.seg_dim))
        if cfg.use_length:
            self.length = nn.Linear(1, cfg.seg_dim)

    def forward(self, audio: Tensor, text: Tensor, sentence: Tensor, pad: Tensor | None = None,
                keywords: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """audio (B, T, 44), text (B, T, 384), sentence (B, 384), keywords (B, K) -> frames (B, T, frame_dim),
        segment (B, seg_dim)."""
        parts = [self.text_in(text).transpose(1, 2)]
        au = None
        if self.cfg.use_audio:
            au = self.audio_front(self.audio_in(audio.transpose(1, 2)))
            parts.append(au)
        h = self.fuse(torch.cat(parts, dim=1))
        if pad is not None:
            h = h.masked_fill(pad[:, None, :], 0.0)
        hf = h if self.time is None else h + self.time(text, pad)
        frames = F.normalize(self.frame_out(self.frame_head(hf)).transpose(1, 2), dim=-1)
        wv = self.words(text)
        if pad is not None:
            wv = wv.masked_fill(pad[..., None], -1e4)
        seg = wv.amax(1)
        if au is not None:
            d = self.down(au).transpose(1, 2)
            seg = seg + self.audio_out(self.high(d, _down_pad(pad, d.shape[1])))
        if self.cfg.use_sentence:
            seg = seg + self.sentence(sentence)
        if self.cfg.use_length:
            seg = seg + self.length(log_length(text, pad))
        if self.cfg.n_keywords and keywords is not None:
            seg = seg + self.keywords(keywords)
        return frames, F.normalize(seg, dim=-1)


class MotionEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        w = cfg.width
        d_in = cfg.motion_pca or cfg.motion_dim
        self.low_in = nn.Conv1d(d_in, w, 3, padding=1)
        self.low = nn.Sequential(*[ConvBlock(w) for _ in range(cfg.motion_low_layers - 1)])
        self.time = TimeFeatures(cfg.time_periods, w) if cfg.time_periods else None
        self.frame_head = ConvBlock(w)
        self.frame_out = nn.Conv1d(w, cfg.frame_dim, 1)
        self.high_in = nn.Conv1d(d_in, w, 3, padding=1)
        self.high_convs = nn.Sequential(
            nn.Conv1d(w, w, 4, stride=2, padding=1), *[ConvBlock(w) for _ in range(cfg.motion_high_convs - 2)]
        )
        self.high = ClsTransformer(w, cfg.heads, 1, cfg.max_frames)
        self.use_length = cfg.use_length
        self.seg_out = nn.Linear(w + int(cfg.use_length), cfg.seg_dim)

    def forward(self, motion: Tensor, pad: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """motion (B, T, D) -> frames (B, T, frame_dim), segment (B, seg_dim)."""
        x = motion.transpose(1, 2)
        if pad is not None:
            x = x.masked_fill(pad[:, None, :], 0.0)
        low = self.low(self.low_in(x))
        if self.time is not None:
            low = low + self.time(motion, pad)
        frames = F.normalize(self.frame_out(self.frame_head(low)).transpose(1, 2), dim=-1)
        h = self.high_convs(F.gelu(self.high_in(x)))
        seg = self.high(h.transpose(1, 2), _down_pad(pad, h.shape[2]))
        if self.use_length:
            seg = torch.cat([seg, log_length(motion, pad)], dim=-1)
        return frames, F.normalize(self.seg_out(seg), dim=-1)


class RetrievalModel(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.speech = SpeechEncoder(cfg)
        self.motion = MotionEncoder(cfg)
        self.null = nn.Parameter(torch.randn(cfg.seg_dim) * 0.1)  # "no gesture", normalised where used
        self.types = nn.Parameter(torch.randn(max(cfg.n_types, 1), cfg.seg_dim) * 0.1)  # one point per type

    def null_point(self) -> Tensor:
        return F.normalize(self.null, dim=-1)

    def type_points(self) -> Tensor:
        return F.normalize(self.types, dim=-1)
