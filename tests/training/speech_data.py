"""Small speech takes in the BEAT and BEAT2 layouts, written by the tests themselves."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.frames import Word
from tests.conftest import smooth_motion
from tests.importers.rigs import write_rig_bvh

SR = 16000
WORDS = [Word("hello", 0.3, 0.7), Word("there", 0.8, 1.2), Word("friends", 1.5, 2.1)]


def write_textgrid_words(path: Path, words: list[Word], duration: float, tier: str = "words") -> None:
    """A minimal long-format TextGrid (for tests and for exporting alignments)."""
    intervals: list[tuple[float, float, str]] = []
    t = 0.0
    for w in words:
        if w.start > t:
            intervals.append((t, w.start, ""))
        intervals.append((w.start, w.end, w.text))
        t = w.end
    if t < duration:
        intervals.append((t, duration, ""))
    lines = [
        'File type = "ooTextFile"', 'Object class = "TextGrid"', "", "xmin = 0", f"xmax = {duration}", "tiers? <exists>",
        "size = 1", "item []:", "    item [1]:", '        class = "IntervalTier"', f'        name = "{tier}"', "        xmin = 0",
        f"        xmax = {duration}", f"        intervals: size = {len(intervals)}",
    ]
    for i, (lo, hi, label) in enumerate(intervals, 1):
        lines += [f"        intervals [{i}]:", f"            xmin = {lo}", f"            xmax = {hi}"]
        lines.append(f'            text = "{label}"')
    path.write_text("\n".join(lines) + "\n")


def speech_wave(seconds: float, seed: int = 0) -> np.ndarray:
    """Voiced bursts on the words, silence between them."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * SR)) / SR
    y = 0.01 * rng.standard_normal(len(t))
    for w in WORDS:
        on = (t >= w.start) & (t < w.end)
        y[on] += 0.3 * np.sin(2 * np.pi * (150 + 40 * np.sin(2 * np.pi * 3 * t[on])) * t[on])
    return y.astype(np.float32)


def write_beat_folder(root: Path, takes: int = 2, seconds: float = 3.0) -> Path:
    import soundfile as sf

    speaker = root / "1"
    speaker.mkdir(parents=True)
    for i in range(takes):
        stem = f"1_wayne_0_{i + 1}_{i + 1}"
        motion = smooth_motion(canonical_skeleton(), frames=int(seconds * 30), seed=i)
        (speaker / f"{stem}.bvh").write_text(write_rig_bvh(motion, "beat", 30.0))
        sf.write(str(speaker / f"{stem}.wav"), speech_wave(seconds, i), SR)
        write_textgrid_words(speaker / f"{stem}.TextGrid", WORDS, seconds)
    return root


def write_beat2_folder(root: Path, reference_bvh: Path, seconds: float = 3.0) -> Path:
    """BEAT2's own layout: smplxflame_30/*.npz, wave16k/*.wav, textgrid/*.TextGrid."""
    import soundfile as sf

    for sub in ("smplxflame_30", "wave16k", "textgrid"):
        (root / sub).mkdir(parents=True)
    shutil.copy(reference_bvh, root / "smplxflame_30" / reference_bvh.name)
    n = int(seconds * 30)
    rng = np.random.default_rng(0)
    t = np.arange(n)[:, None] / 30
    poses = 0.2 * np.sin(2 * np.pi * rng.uniform(0.3, 1.0, (1, 165)) * t)
    np.savez(root / "smplxflame_30" / "2_scott_0_9_9.npz", poses=poses, trans=np.zeros((n, 3)), mocap_frame_rate=30.0,
             betas=np.zeros(300))
    sf.write(str(root / "wave16k" / "2_scott_0_9_9.wav"), speech_wave(seconds), SR)
    write_textgrid_words(root / "textgrid" / "2_scott_0_9_9.TextGrid", WORDS, seconds)
    return root
