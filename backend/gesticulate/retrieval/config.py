"""Configurations of the retrieval model, its losses and its training, saved beside the checkpoint as JSON."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from gesticulate.retrieval.augment import AugmentConfig


@dataclass(frozen=True)
class ModelConfig:
    audio_dim: int = 44
    text_dim: int = 384
    motion_dim: int = 52 * 6 + 4  # raw per-frame motion features
    motion_pca: int = 48  # fixed PCA projection in front of the motion encoder (0: none)
    width: int = 64  # channels of the convolutional fronts and transformers
    frame_dim: int = 64  # frame-level (low) embedding
    seg_dim: int = 128  # segment-level (high) embedding
    motion_low_layers: int = 6  # TM2T-style 1D conv stack (paper: 10)
    motion_high_convs: int = 4  # strided + residual convs before the transformer (paper: 18)
    speech_layers: int = 2  # transformer layers over the fused speech frames
    heads: int = 4
    max_frames: int = 256  # positional table length after the high branch's 2x downsampling (= 512 input frames)
    use_audio: bool = True  # ablation: without the audio branch
    use_sentence: bool = True  # ablation: without the sentence-embedding (CLIP-role) branch
    # The clip's log length entered both segment embeddings while speech was timed to its unit; clips are now
    # per sentence and stretched to a unit of their type, so their length says nothing about the unit.
    use_length: bool = False
    # Frame-level time features (sinusoids of the time since the clip's start and until its end, periods in
    # seconds): they answered the frame test by themselves (98.7 %), so they are off; () for none.
    time_periods: tuple[float, ...] = ()
    word_hidden: int = 256  # hidden width of the per-word MLP head (0: linear)
    n_keywords: int = 0  # types whose keyword hits enter the segment embedding (set from the data; 0: none)
    n_types: int = 0  # learned type points in the segment space (set from the data; 0: none)


@dataclass(frozen=True)
class LossConfig:
    tau: float = 0.07
    pos_window: int = 5  # frame positives within +-5 (eq. 3)
    neg_window: int = 25  # frame negatives within +-25
    lam: float = 0.8  # eq. 4: lam * L_seg + (1 - lam) * L_frame
    lam1: float = 0.7  # eq. 5: segment-level distillation mix
    lam2: float = 0.7  # eq. 6: frame-level distillation mix
    lam3: float = 0.2  # eq. 7: lam3 * L_frame^mod + (1 - lam3) * L_seg^mod
    lam4: float = 0.8  # eq. 8: lam4 * L_InfoNCE + (1 - lam4) * L_MoD
    momentum: float = 0.995  # EMA of the teacher
    distill: bool = True  # ablation: without momentum distillation (lam4 = 1)
    frame_level: bool = True  # ablation: without the frame level (segment loss only)
    # Weight of another unit of the same type as a soft positive in eq. 2 (the paper's exact-unit InfoNCE: 0).
    # Units of a type share their example sentences, so treating them as negatives asks the speech tower
    # to tell identical sentences apart.
    type_positive: float = 0.5
    bank: float = 0.5  # weight of ``bank_infonce`` added to the total (0: in-batch negatives only, as the paper)
    neutral: float = 0.5  # weight of the null-class loss on neutral speech (bank + null point, speech only)
    # Weight of the type-point losses: speech segments and unit motions each classified among the type points
    # (speech also against the no-gesture point), so that both towers gather a type's clips round one point.
    types: float = 1.0


@dataclass(frozen=True)
class TrainConfig:
    minutes: float = 10.0
    max_steps: int = 4000
    batch: int = 24
    lr: float = 2e-3
    weight_decay: float = 0.01
    crop: int = 200  # longest training clip in frames (random crop beyond)
    neutral_batch: int = 8  # neutral sentences per step for the null class
    threads: int = 2
    seed: int = 0
    augment: AugmentConfig = field(default_factory=AugmentConfig)


@dataclass(frozen=True)
class TextTuneConfig:
    """Fine-tuning of the full model's MiniLM as a type classifier (``retrieval/text_tuning.py``)."""

    epochs: float = 6.0
    minutes: float = 30.0  # wall-clock bound (6 epochs took 15 min at load 10); the cosine follows the epochs
    batch: int = 32
    lr: float = 1e-4  # the encoder's
    head_lr: float = 2e-3
    weight_decay: float = 0.01
    label_smoothing: float = 0.1
    word_drop: float = 0.1
    p_transcript: float = 0.5  # lower case, no punctuation
    p_window: float = 0.3  # cut to a run-time window (around the keyword for a gesture sentence)
    seed: int = 0
    threads: int = 1


@dataclass(frozen=True)
class RetrievalConfig:
    name: str = "full"
    model: ModelConfig = field(default_factory=ModelConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    train: TrainConfig = field(default_factory=TrainConfig)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(self.to_json(), indent=1) + "\n")

    @staticmethod
    def from_json(doc: dict[str, Any]) -> RetrievalConfig:
        def make(cls: type, d: dict[str, Any]) -> Any:
            kw = {}
            for f in fields(cls):
                if f.name not in d:
                    continue
                v = d[f.name]
                if f.name == "augment":
                    v = make(AugmentConfig, v)
                elif isinstance(v, list):
                    v = tuple(v)
                kw[f.name] = v
            return cls(**kw)

        return RetrievalConfig(
            name=doc.get("name", "full"), model=make(ModelConfig, doc.get("model", {})),
            loss=make(LossConfig, doc.get("loss", {})), train=make(TrainConfig, doc.get("train", {})),
        )

    @staticmethod
    def load(path: Path) -> RetrievalConfig:
        return RetrievalConfig.from_json(json.loads(path.read_text()))


def ablation(name: str, base: RetrievalConfig) -> RetrievalConfig:
    """The paper's Table 5 variants of ``base``."""
    from dataclasses import replace

    m, lo = base.model, base.loss
    variants = {
        "full": (m, lo),
        "no_audio": (replace(m, use_audio=False), lo),
        "no_sentence": (replace(m, use_sentence=False), lo),
        "no_audio_no_sentence": (replace(m, use_audio=False, use_sentence=False), lo),
        "no_distill": (m, replace(lo, distill=False)),
        "no_frame": (m, replace(lo, frame_level=False)),
        "no_keywords": (replace(m, n_keywords=0), lo),
        "no_type_points": (replace(m, n_types=0), lo),
    }
    if name not in variants:
        raise KeyError(f"unknown ablation {name!r}; one of {sorted(variants)}")
    mm, ll = variants[name]
    return replace(base, name=name, model=mm, loss=ll)


ABLATIONS = ("no_audio", "no_sentence", "no_audio_no_sentence", "no_distill", "no_frame", "no_keywords", "no_type_points")
