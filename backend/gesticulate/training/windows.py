"""Random training windows with the classifier-free dropout of each condition."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import FEATURE_DIM
from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.representation import MotionBasis, Normalizer
from gesticulate.text.encoder import EMBED_DIM
from gesticulate.training.data import Clip
from gesticulate.training.pairing import PairedSpeech, pick_weights, warp_motion

_Scalar = TypeVar("_Scalar", bound=np.generic)


@dataclass
class Batch:
    x0: NDArray[np.float32]  # (B, W, D) normalised motion (on the basis axes, where there is one)
    audio: NDArray[np.float32]  # (B, W, 44)
    text: NDArray[np.float32]  # (B, W, 384)
    seed: NDArray[np.float32]  # (B, S, D)
    style: NDArray[np.float32]  # (B, 384)
    keep: NDArray[np.float32]  # (B, 4): audio, text, style, seed


def _window(a: NDArray[_Scalar], start: int, length: int, pad_edge: bool) -> NDArray[_Scalar]:
    part = a[start : start + length]
    if len(part) < length:
        # Short takes: hold the last pose (motion) or silence (speech, text) to fill the window.
        mode: Literal["edge", "constant"] = "edge" if pad_edge else "constant"
        part = np.pad(part, [(0, length - len(part))] + [(0, 0)] * (a.ndim - 1), mode=mode)
    return part


@dataclass
class WindowSampler:
    """Draws windows: a fraction ``p_speech`` from the speech clips, the rest from the styled ones.

    ``style_embeddings`` maps a style label to the embeddings of its paraphrases; one is
    drawn per window. Speech clips (no style label) are shown as "normal" a fraction
    ``p_speech_normal`` of the time, so that speech and a style prompt are seen together where
    nothing else shows them. A fraction ``p_paired`` of the styled windows is paired with speech
    from ``paired`` (``training/pairing.py``: recorded and espeak-ng speech): the motion
    time-warped to the speech's clock, with the recorded speech's own words; only clips whose
    content is in ``paired_contents``, where that is given.
    """

    styled: list[Clip]
    speech: list[Clip]
    cfg: GeneratorConfig
    normalizer: Normalizer
    style_embeddings: dict[str, NDArray[np.float32]]
    p_speech: float = 0.35
    basis: MotionBasis | None = None  # windows on its axes (cfg.motion_dim of them), else normalised features
    paired: list[PairedSpeech] = field(default_factory=list)
    p_paired: float = 0.0
    paired_recorded_share: float = 0.5  # of the paired windows, drawn from recorded speech (where the pool has any)
    p_speech_normal: float = 0.5
    paired_contents: frozenset[str] = frozenset()  # empty: any styled clip may be paired

    def __post_init__(self) -> None:
        if not self.styled and not self.speech:
            raise ValueError("no training clips")
        if (self.basis is None) != (self.cfg.basis_dims == 0):
            raise ValueError("a config with a motion basis needs one, and one without none")
        lengths = np.array([max(c.frames, 1) for c in self.styled], dtype=np.float64)
        self._styled_p = lengths / lengths.sum() if len(lengths) else lengths
        speech_len = np.array([max(c.frames, 1) for c in self.speech], dtype=np.float64)
        self._speech_p = speech_len / speech_len.sum() if len(speech_len) else speech_len
        self._paired_p = pick_weights(self.paired, self.paired_recorded_share) if self.paired else np.zeros(0)

    def _pick(self, rng: np.random.Generator) -> tuple[Clip, bool]:
        use_speech = bool(self.speech) and (not self.styled or rng.random() < self.p_speech)
        if use_speech:
            clip = self.speech[rng.choice(len(self.speech), p=self._speech_p)]
        else:
            clip = self.styled[rng.choice(len(self.styled), p=self._styled_p)]
        return clip, use_speech

    def sample(self, batch: int, rng: np.random.Generator) -> Batch:
        cfg = self.cfg
        w, s = cfg.window, cfg.seed_frames
        x0 = np.zeros((batch, w, cfg.motion_dim), np.float32)
        audio = np.zeros((batch, w, FEATURE_DIM), np.float32)
        text = np.zeros((batch, w, EMBED_DIM), np.float32)
        style = np.zeros((batch, EMBED_DIM), np.float32)
        keep = np.zeros((batch, 4), np.float32)
        for b in range(batch):
            clip, is_speech = self._pick(rng)
            motion = clip.motion
            if clip.mirror_motion is not None and rng.random() < 0.5:
                motion = clip.mirror_motion
            pairable = not self.paired_contents or clip.content in self.paired_contents
            if not is_speech and self.paired and pairable and rng.random() < self.p_paired:
                speech = self.paired[rng.choice(len(self.paired), p=self._paired_p)]
                a0 = int(rng.integers(0, max(speech.frames - w, 0) + 1))
                clock = _window(speech.clock, a0, w, pad_edge=True)
                m0 = float(rng.uniform(0.0, max(clip.frames - 1 - clock.sum(), 0.0)))
                window = warp_motion(motion, clock, m0)
                audio[b] = _window(speech.audio, a0, w, pad_edge=False)
                keep[b, 0] = float(rng.random() >= cfg.p_drop_audio)
                if speech.text is not None:
                    text[b] = _window(speech.text, a0, w, pad_edge=False)
                    keep[b, 1] = float(rng.random() >= cfg.p_drop_text)
            else:
                start = int(rng.integers(0, max(clip.frames - w, 0) + 1))
                window = _window(motion, start, w, pad_edge=True)
                if clip.audio is not None:
                    audio[b] = _window(clip.audio, start, w, pad_edge=False)
                    keep[b, 0] = float(rng.random() >= cfg.p_drop_audio)
                if clip.text is not None:
                    text[b] = _window(clip.text, start, w, pad_edge=False)
                    keep[b, 1] = float(rng.random() >= cfg.p_drop_text)
            z = self.normalizer.encode(np.asarray(window, dtype=np.float64))  # as numpy promoted it
            x0[b] = z if self.basis is None else self.basis.encode(z)
            label = clip.style
            if label is None and is_speech and rng.random() < self.p_speech_normal:
                label = "normal"
            if label is not None and label in self.style_embeddings:
                table = self.style_embeddings[label]
                style[b] = table[rng.integers(len(table))]
                keep[b, 2] = float(rng.random() >= cfg.p_drop_style)
            keep[b, 3] = float(rng.random() >= cfg.p_drop_seed)
        return Batch(x0, audio * keep[:, 0, None, None], text * keep[:, 1, None, None], x0[:, :s].copy(), style, keep)
