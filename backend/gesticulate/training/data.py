"""Training clips for the generator and the loaders of the data layouts it can learn from.

A ``Clip`` holds one take as model features at 30 fps: motion (raw, before normalisation),
and where present, speech features, word-aligned text features and a style label.
Layouts: the Bandai takes of ``../shared/data`` (style labels, no speech), the BEAT2 take
there (speech + words), a BEAT folder (``<speaker>/<id>.bvh|.wav|.TextGrid``) and a BEAT2
folder (SMPL-X ``.npz`` with ``.wav`` and ``.TextGrid`` of the same name anywhere below it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import audio_features, normalize
from gesticulate.constants import FPS
from gesticulate.diffusion.representation import motion_to_features
from gesticulate.importers.catalog import Take, find_takes
from gesticulate.motion.motion import Motion, mirror, resample
from gesticulate.text.encoder import TextEncoder
from gesticulate.text.frames import Word, frame_text_features
from gesticulate.transcript.textgrid import read_textgrid

# Bandai contents that are gestures one makes while talking; locomotion, fighting and dance
# takes are left out so that the generator does not walk off or punch while speaking.
CONVERSATIONAL = frozenset(
    {"bow", "bye", "byebye", "guide", "respond", "call", "wave-left-hand", "wave-right-hand", "wave-both-hands",
     "raise-up-left-hand", "raise-up-right-hand", "raise-up-both-hands"}
)


@dataclass
class Clip:
    name: str
    motion: NDArray[np.float32]  # (T, motion_dim) raw features
    audio: NDArray[np.float32] | None = None  # (T, 44), normalised per utterance
    text: NDArray[np.float32] | None = None  # (T, 384)
    style: str | None = None
    words: tuple[Word, ...] = ()
    mirror_motion: NDArray[np.float32] | None = None  # the mirror image's features, where loaded
    content: str | None = None  # what the take performs (a Bandai content such as "respond"), where known

    @property
    def frames(self) -> int:
        return int(self.motion.shape[0])

    def slice(self, start: int, stop: int, name: str | None = None) -> Clip:
        words = tuple(
            Word(w.text, w.start - start / FPS, w.end - start / FPS) for w in self.words
            if start / FPS <= w.start < stop / FPS
        )
        return Clip(
            name or self.name, self.motion[start:stop],
            None if self.audio is None else self.audio[start:stop], None if self.text is None else self.text[start:stop],
            self.style, words, None if self.mirror_motion is None else self.mirror_motion[start:stop], self.content,
        )


def is_bandai_holdout(take: Take) -> bool:
    """Held out for evaluation: dataset-2's fifth take of every content and style, dataset-1's "bye"."""
    stem = take.path.stem
    return stem.endswith("_005") if stem.startswith("dataset-2") else take.name == "bye"


def speech_clip(name: str, motion: Motion, wave: NDArray, sr: int, words: list[Word], encoder: TextEncoder | None) -> Clip:
    motion = resample(motion, FPS)
    n = min(motion.num_frames, int(len(wave) / sr * FPS))
    feats = motion_to_features(motion.slice(0, n)).astype(np.float32)
    audio = normalize(audio_features(wave, sr, FPS, n_frames=n))
    text = frame_text_features(words, n, FPS, encoder) if encoder is not None else None
    clip = Clip(name, feats, audio, text, None, tuple(words))
    clip.mirror_motion = motion_to_features(mirror(motion.slice(0, n))).astype(np.float32)
    return clip


def read_wave(path: Path) -> tuple[NDArray, int]:
    import soundfile as sf

    wave, sr = sf.read(str(path), dtype="float32", always_2d=True)
    wave = wave.mean(axis=1)
    if sr != 16000:
        import librosa

        wave, sr = librosa.resample(wave, orig_sr=sr, target_sr=16000), 16000
    return wave, sr


def load_bandai_clips(data_root: Path, split: str = "train", mirrored: bool = False) -> list[Clip]:
    """Conversational Bandai takes of ``split`` ("train", "holdout" or "all"), optionally with their mirror images."""
    clips = []
    for take in find_takes(data_root):
        if take.source != "bandai" or take.name not in CONVERSATIONAL:
            continue
        held = is_bandai_holdout(take)
        if (split == "train" and held) or (split == "holdout" and not held):
            continue
        motion = resample(take.load(), FPS)
        variants = [motion, mirror(motion)] if mirrored else [motion]
        for i, m in enumerate(variants):
            name = take.id + ("-mirror" if i else "")
            clips.append(Clip(name, motion_to_features(m).astype(np.float32), style=take.style, content=take.name))
    return clips


def load_beat2_folder(root: Path, encoder: TextEncoder | None) -> list[Clip]:
    """Every SMPL-X npz below ``root`` that has a .wav and a .TextGrid of the same stem somewhere below it."""
    from gesticulate.importers.smplx import import_smplx_npz

    wavs = {p.stem: p for p in root.rglob("*.wav")}
    grids = {p.stem: p for p in root.rglob("*.TextGrid")}
    clips = []
    for npz in sorted(root.rglob("*.npz")):
        if npz.stem not in wavs:
            continue
        wave, sr = read_wave(wavs[npz.stem])
        words = read_textgrid(grids[npz.stem]) if npz.stem in grids else []
        clips.append(speech_clip(f"beat2-{npz.stem}", import_smplx_npz(npz), wave, sr, words, encoder))
    return clips


def load_beat_folder(root: Path, encoder: TextEncoder | None) -> list[Clip]:
    """BEAT layout: ``<speaker>/<id>.bvh`` with ``<id>.wav`` and ``<id>.TextGrid`` beside it."""
    from gesticulate.importers.detect import import_motion

    clips = []
    for bvh in sorted(root.glob("*/*.bvh")):
        wav = bvh.with_suffix(".wav")
        if not wav.is_file():
            continue
        grid = bvh.with_suffix(".TextGrid")
        wave, sr = read_wave(wav)
        words = read_textgrid(grid) if grid.is_file() else []
        clips.append(speech_clip(f"beat-{bvh.parent.name}-{bvh.stem}", import_motion(bvh), wave, sr, words, encoder))
    return clips


def split_clip(clip: Clip, train_fraction: float = 0.8) -> tuple[Clip, Clip]:
    """First ``train_fraction`` of a take to train on, the rest held out."""
    cut = round(clip.frames * train_fraction)
    return clip.slice(0, cut, clip.name + "-train"), clip.slice(cut, clip.frames, clip.name + "-holdout")


def mirrored(clip: Clip) -> Clip:
    """The mirror image of a speech clip, its speech and words unchanged (handedness is free)."""
    if clip.mirror_motion is None:
        raise ValueError(f"{clip.name} was loaded without its mirror image")
    return Clip(clip.name + "-mirror", clip.mirror_motion, clip.audio, clip.text, clip.style, clip.words, content=clip.content)
