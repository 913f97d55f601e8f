"""``G = Model(A, T, S, P)``: speech audio, transcript, style command and seed pose in; gestures out.

One way through: decode -> features and transcript (side by side) -> retrieval -> generation
around the retrieved units -> seams -> motion exactly as long as the audio. Run time is numpy
and onnxruntime only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, DecodedAudio, decode_audio
from gesticulate.audio.features import audio_features
from gesticulate.blending.clips import held_mask
from gesticulate.blending.seams import SeamConfig, join_seams
from gesticulate.constants import FPS, GAMMA_RANGE
from gesticulate.diffusion.sampler import Generator
from gesticulate.formats.bvh import format_bvh
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.library.store import GestureLibrary, load_library
from gesticulate.motion.motion import Motion, resample
from gesticulate.paths import MODELS_DIR
from gesticulate.pipeline.compose import generate_around, place_clips
from gesticulate.pipeline.conditions import build_conditions, speech_frames
from gesticulate.pipeline.pauses import settle_pauses
from gesticulate.retrieval.inference import Placement, Retriever
from gesticulate.text.encoder import TextEncoder
from gesticulate.transcript.align import align
from gesticulate.transcript.engines import AsrConfig, load_recognizer
from gesticulate.transcript.recognizer import ENGLISH, Recognizer, Transcription
from gesticulate.transcript.words import Word, normalize_word

STAGES = ("decode", "transcribe", "retrieve", "generate", "blend")
# Rough share of the run time per stage, so that one progress fraction can cover the whole job.
STAGE_WEIGHTS = {"decode": 0.03, "transcribe": 0.37, "retrieve": 0.1, "generate": 0.42, "blend": 0.08}
MAX_STYLE_CHARS = 200  # a style command is a phrase; longer input is cut, not refused
Progress = Callable[[str, float], None]


def overall_fraction(stage: str, fraction: float) -> float:
    """The whole run's fraction done when ``stage`` is ``fraction`` done (stages weighted by their usual share)."""
    done = sum(STAGE_WEIGHTS[s] for s in STAGES[: STAGES.index(stage)])
    return min(1.0, done + STAGE_WEIGHTS[stage] * fraction)


class SynthesisError(ValueError):
    """A request the pipeline cannot serve; the message is meant for the user."""


@dataclass(frozen=True)
class SynthesisRequest:
    style: str = ""
    transcript: str | None = None  # given: forced alignment instead of recognition
    gamma: float | None = None  # None: automatic (eq. 24)
    seed: int = 0
    seed_pose: Motion | None = None  # default: the training data's mean pose, standing still
    steps: int | None = None  # DDIM steps; None: the model's default

    def checked(self) -> SynthesisRequest:
        lo, hi = GAMMA_RANGE
        if self.gamma is not None and not (lo <= self.gamma <= hi and np.isfinite(self.gamma)):
            raise SynthesisError(f"gamma must lie in [{lo:g}, {hi:g}], got {self.gamma}")
        if self.steps is not None and not 1 <= self.steps <= 200:
            raise SynthesisError(f"steps must lie in 1..200, got {self.steps}")
        style = " ".join(self.style.split())[:MAX_STYLE_CHARS]
        transcript = self.transcript if self.transcript and self.transcript.strip() else None
        return SynthesisRequest(style, transcript, self.gamma, int(self.seed), self.seed_pose, self.steps)

    def to_message(self) -> dict[str, Any]:
        """The request as plain JSON values (to another process); a seed pose does not travel."""
        if self.seed_pose is not None:
            raise ValueError("a request with a seed pose cannot be sent as a message")
        return {k: v for k, v in asdict(self).items() if k != "seed_pose"}

    @classmethod
    def from_message(cls, message: dict[str, Any]) -> SynthesisRequest:
        return cls(**message)


@dataclass
class SynthesisResult:
    motion: Motion
    words: list[Word]
    placements: list[Placement]
    gamma: float | None  # None when there was no style command
    inverted_prompt: str
    timings: dict[str, float]
    audio: DecodedAudio
    request: SynthesisRequest

    def document(self) -> dict[str, Any]:
        """The motion JSON of ``shared/motion.schema.json``."""
        words = [{"word": w.text, "start": round(w.start, 3), "end": round(w.end, 3)} for w in self.words]
        segments = [
            {"unit": p.unit, "type": p.type, "start": round(p.start, 3), "end": round(p.end, 3), "score": round(p.score, 4),
             "word": p.word_text}
            for p in self.placements
        ]
        return motion_to_json(self.motion, words=words, segments=segments, gamma=self.gamma)

    def bvh(self) -> str:
        return format_bvh(self.motion)


@dataclass(frozen=True)
class GestureModels:
    """What draws the motion: the generator, the retriever and its library, the text encoder."""

    generator: Generator
    retriever: Retriever
    library: GestureLibrary
    encoder: TextEncoder

    @classmethod
    def load(cls, models_dir: Path = MODELS_DIR, threads: int = 2) -> GestureModels:
        from gesticulate.text.encoder import default_encoder

        encoder = default_encoder(str(models_dir / "text"))
        generator = Generator.load(models_dir / "generator", threads=threads)
        retriever = Retriever(models_dir / "retrieval", threads=1, encoder=encoder)
        # librosa's first call imports and compiles (numba) for ~3 s: pay it here, not in the first take.
        audio_features(np.zeros(DEFAULT_SAMPLE_RATE, np.float32), DEFAULT_SAMPLE_RATE, FPS)
        return cls(generator, retriever, load_library(models_dir / "library"), encoder)


@dataclass
class Synthesizer:
    """Every model of the pipeline, loaded once. The drawing models may still be loading in a thread
    (``load(background=True)``): the first use waits for them, and a loading error is raised there."""

    loading: GestureModels | Future[GestureModels]
    recognizer: Recognizer
    threads: int = 2
    seams: SeamConfig = field(default_factory=SeamConfig)

    @classmethod
    def load(cls, models_dir: Path = MODELS_DIR, threads: int = 2, asr: AsrConfig | None = None,
             background: bool = False) -> Synthesizer:
        """`asr` None: the recogniser the environment names (Whisper by default). ``background``: the drawing models
        load beside the recogniser and its first chunk (a fresh command line: recognition comes first anyway)."""
        models: GestureModels | Future[GestureModels]
        if background:
            pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="load-models")
            models = pool.submit(GestureModels.load, models_dir, threads)
            pool.shutdown(wait=False)
        else:
            models = GestureModels.load(models_dir, threads)
        return cls(models, load_recognizer(asr or AsrConfig.from_env(threads=threads)), threads)

    @property
    def models(self) -> GestureModels:
        if isinstance(self.loading, Future):
            self.loading = self.loading.result()
        return self.loading

    @property
    def generator(self) -> Generator:
        return self.models.generator

    @property
    def retriever(self) -> Retriever:
        return self.models.retriever

    @property
    def library(self) -> GestureLibrary:
        return self.models.library

    @property
    def encoder(self) -> TextEncoder:
        return self.models.encoder

    def synthesize_file(
        self, data: bytes | Path, request: SynthesisRequest, progress: Progress | None = None, max_seconds: float | None = None,
    ) -> SynthesisResult:
        t0 = time.perf_counter()
        _report(progress, "decode", 0.0)
        audio = decode_audio(data, sample_rate=DEFAULT_SAMPLE_RATE, max_seconds=max_seconds)
        _report(progress, "decode", 1.0)
        return self.synthesize(audio, request, progress, {"decode": time.perf_counter() - t0})

    def synthesize(
        self, audio: DecodedAudio, request: SynthesisRequest, progress: Progress | None = None,
        timings: dict[str, float] | None = None,
    ) -> SynthesisResult:
        """The stages in order, each timed: transcribe, retrieve, generate, blend (join seams, settle pauses)."""
        if audio.sample_rate != DEFAULT_SAMPLE_RATE:
            raise SynthesisError(f"expected {DEFAULT_SAMPLE_RATE} Hz audio, got {audio.sample_rate} Hz")
        req = request.checked()
        timings = dict(timings or {})
        n_frames = frames_for(len(audio.samples), audio.sample_rate)
        clock = time.perf_counter()

        # Recognition runs beside the features (CTranslate2 and pocketsphinx's workers leave the GIL free).
        _report(progress, "transcribe", 0.0)
        with ThreadPoolExecutor(max_workers=1) as pool:
            words_job = pool.submit(self.transcribe, audio, req.transcript)
            feats = audio_features(audio.samples, audio.sample_rate, FPS, n_frames)
            heard = words_job.result()
        words = heard.english_words()  # another language's words must not reach the English text models
        clock = _lap(timings, "transcribe", clock)
        _report(progress, "transcribe", 1.0)

        placements = self.retriever.retrieve_features(words, feats) if words else []
        clock = _lap(timings, "retrieve", clock)
        _report(progress, "retrieve", 1.0)

        cond, choice = build_conditions(feats, words, req.style, req.gamma, self.encoder, FPS)
        clips = place_clips(placements, self.library, self.generator, n_frames, self.seams.fade)
        seed = self.generator.seed_features(req.seed_pose)
        rng = np.random.default_rng(req.seed)
        steps = req.steps or self.generator.cfg.sample_steps
        generated, clips = generate_around(self.generator, cond, clips, n_frames, seed, steps, rng,
                                           lambda f: _report(progress, "generate", f))
        clock = _lap(timings, "generate", clock)

        joined = join_seams(self.generator, cond, generated, clips, seed, rng, self.seams)
        settled = settle_pauses(joined, speech_frames(heard.words, n_frames, FPS), held_mask(clips, n_frames), FPS)
        start_xz = None if req.seed_pose is None else resample(req.seed_pose, FPS).root_positions[-1, [0, 2]]
        meta = {
            "generator": "diffusion+retrieval", "style_prompt": req.style, "inverted_prompt": choice.inverted_prompt,
            "seed": req.seed, "steps": steps, "transcript": "aligned" if req.transcript else "recognised",
            "audio_seconds": round(audio.duration, 3), **heard.metadata(),
        }
        motion = self.generator.decode_motion(settled, start_xz, meta)
        _lap(timings, "blend", clock)
        _report(progress, "blend", 1.0)
        kept = [c.placement for c in clips]
        return SynthesisResult(motion, heard.words, kept, choice.gamma, choice.inverted_prompt, timings, audio, req)

    def transcribe(self, audio: DecodedAudio, transcript: str | None) -> Transcription:
        if transcript:
            # The given text, timed by forced alignment: its word times beat Whisper's own (docs/ASR.md).
            words = [w for w in align(audio.samples, audio.sample_rate, transcript) if normalize_word(w.text)]
            return Transcription(words, ENGLISH, None, "aligned")
        return self.recognizer.transcribe(audio.samples, audio.sample_rate)


def frames_for(n_samples: int, rate: int, fps: float = FPS) -> int:
    """Frames that cover the audio: frame i is shown from i / fps, so the last one starts before the audio ends."""
    return max(1, int(np.ceil(n_samples * fps / rate - 1e-6)))


def _lap(timings: dict[str, float], stage: str, clock: float) -> float:
    """Record the time since ``clock`` as ``stage``'s and return the new clock."""
    now = time.perf_counter()
    timings[stage] = round(now - clock, 4)
    return now


def _report(progress: Progress | None, stage: str, fraction: float) -> None:
    if progress is not None:
        progress(stage, float(np.clip(fraction, 0.0, 1.0)))


__all__ = ["STAGES", "STAGE_WEIGHTS", "GestureModels", "SynthesisError", "SynthesisRequest", "SynthesisResult", "Synthesizer"]
