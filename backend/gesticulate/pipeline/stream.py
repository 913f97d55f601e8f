"""Streamed takes: the batch pipeline run front to back in generator windows, each finished stretch published at once.

Decision: the stream is the batch pipeline cut in time, not another model. The same functions
draw the same windows in the same order from the same random numbers (one window of
``Generator.sample_window`` per step, seeded by the last frames of the one before), so a streamed
take equals the batch take of the same seed wherever the streamed run knew what the batch run
knew. A window is drawn as soon as its frames are settled: the words under it and a look-ahead
after it are recognised (a unit is placed with its one-third point on its word, so it starts
before the word), and no unit found later can reach back into it. Seams (eq. 25, 26) are joined
when the motion on both sides exists, pauses settle once the motion around a frame is final, and
a frame is published only when nothing can change it any more: the pieces, laid end to end, are
the finished take's frames exactly.

Where a streamed take may differ from the batch one (README, "Streamed takes"):
- what depends on words not yet recognised: the pause value of the speech condition (the mean
  over the pauses heard so far), the words' contextual text vectors (read with the words before
  them only), the automatic gamma (from the words known when the first window is drawn), the
  side of a one-hand unit (it alternates from the one before, which a later retrieval call does
  not see), and a unit whose word comes too late to start before frames already drawn (left out);
- the speech features' normalisation uses the 30 s pieces analysed so far (one piece: the same);
- the seam regions of eq. 26 are redrawn with their own random numbers, as they become ready (the
  batch run redraws them all in one batch after generation), so those frames differ, the settled
  motion within a second of them, and the ground path after them by a constant offset;
- recognition: the chunks are cut differently (``stream_chunks``: a short first one, the first gesture waits
  for it), and each is recognised with the words before it as context;
- the first window is drawn once the first chunk's words reach ``LOOKAHEAD_S`` past it, without the look-back
  of ``OPEN_WORDS``: a unit that would start in it where the look-back does not reach yet is left out.
With a transcript all words are known at once and only the seam regions differ (tested).
"""

from __future__ import annotations

import itertools
import math
import queue
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, DecodedAudio
from gesticulate.audio.features import CHUNK_S, PAD_S, analyse_piece, normalize
from gesticulate.blending.clips import Clip, adopt_generated, held_mask, known_frames
from gesticulate.blending.crossfade import crossfade_seams
from gesticulate.blending.holds import enliven_holds, hold_channels
from gesticulate.blending.resample import Region, resample_seams, seam_regions, window_around
from gesticulate.constants import FPS
from gesticulate.diffusion.representation import upper_body_channels
from gesticulate.diffusion.sampler import Conditions
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.motion.motion import Motion, resample
from gesticulate.pipeline.compose import keep_torso_lean, place_clips
from gesticulate.pipeline.conditions import StyleChoice, choose_gamma, hold_pauses, speech_frames
from gesticulate.pipeline.pauses import settle_pauses, settling
from gesticulate.pipeline.synthesize import (
    Progress,
    SynthesisError,
    SynthesisRequest,
    SynthesisResult,
    Synthesizer,
    frames_for,
)
from gesticulate.retrieval.inference import WINDOW_WORDS, Placement, WindowCache
from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.frames import frame_text_features
from gesticulate.transcript.recognizer import Transcription
from gesticulate.transcript.vad import Chunk, cut_points, plan_chunks, quietest_sample
from gesticulate.transcript.words import Word, normalize_word

Array = NDArray[np.float32]
T = TypeVar("T")

# The first speech chunk ends at the first pause after this time of the take: the first window (3.7 s) is drawn
# once the words up to LOOKAHEAD_S after it are known (``frontier``). Whisper's encoder reads at least 10 s (0.12 s
# of one core), and decoding costs ~0.02 s a word: a short first chunk is what makes the first gesture early.
LEAD_S = 6.0
LEAD_SLACK = 1.5  # no pause before LEAD_S * LEAD_SLACK: the first chunk is cut at its quietest frame there
# Each later chunk spans at most RAMP times the speech before it, so the motion ahead of the page grows with every
# chunk, and at most JOIN_S: one Whisper call reads 30 s, and a longer chunk is heard with more context.
RAMP = 2.0
JOIN_S = 30.0
MIN_CHUNK_S = 2.0  # no chunk shorter than this, unless the speech is

# Pieces go out at once while less than this much motion is published ahead of where the page
# plays (counted from the first piece); further ahead, seams are joined once per recognised chunk,
# in bigger batches, and the speech features are analysed ahead of need.
HUNGRY_S = 8.0
# Recognised speech needed after a window before it is drawn: a unit found on a later word starts
# a third of its length before it; units up to 3x this long start where the batch run puts them.
LOOKAHEAD_S = 2.0
SETTLE_MARGIN = 30  # frames of final motion each side of a frame before its pauses settle (two 1 s moving means)
# The look-back of a retrieval window: a window of up to max(WINDOW_WORDS) words may place its unit on
# any of its words, so the last words heard may still get a unit once the next words are known.
OPEN_WORDS = max(WINDOW_WORDS) - 1


def drawing_threads(cpus: int) -> int:
    """onnxruntime threads for the drawing of a streamed take on ``cpus`` cores: Whisper has one of them the whole
    time, and a second drawing thread only fights it (idle, the 64 s BEAT2 take streamed 31 % slower on 2)."""
    return max(1, cpus - 1)


@dataclass(frozen=True)
class Heard:
    """Words recognised in one step; every word that starts before ``horizon`` seconds is now known."""

    words: list[Word]  # what the English text models may read (none of another language's)
    spoken: list[Word]  # every word heard: where someone speaks, for the pauses
    horizon: float
    transcription: Transcription


@dataclass(frozen=True)
class Piece:
    """Finished frames ``start .. start + len(motion)`` of a take of ``total`` frames."""

    index: int
    start: int
    total: int
    motion: Motion
    words: list[Word]  # every word known when the piece was made
    placements: list[Placement]

    def document(self) -> dict[str, Any]:
        """The motion JSON's ``frames`` in a piece, with the words and units known so far."""
        doc = motion_to_json(self.motion, words=_word_docs(self.words), segments=_segment_docs(self.placements))
        return {"index": int(self.index), "start": int(self.start), "total": int(self.total), "fps": doc["fps"],
                "joints": doc["joints"], "frames": doc["frames"], "words": doc["words"], "segments": doc["segments"]}


Publish = Callable[[Piece], None]


# --- hearing: the one place that calls the recogniser --------------------------------------------------------------

def stream_chunks(samples: NDArray, rate: int, lead_s: float = LEAD_S, join_s: float = JOIN_S) -> list[Chunk]:
    """Contiguous chunks over the speech, cut in pauses: the first at the first pause after ``lead_s`` of the take,
    each later one as long as it may be (``RAMP`` times the speech before it, at most ``join_s``).

    Silences inside a chunk cost nothing: the recogniser's own VAD drops them.
    """
    planned = plan_chunks(samples, rate)
    if not planned:
        return []
    start, end = planned[0].start, planned[-1].end
    cuts = np.array(sorted({*cut_points(samples, rate), *(c.end for c in planned[:-1])}), dtype=np.int64)
    shortest = round(MIN_CHUNK_S * rate)

    def limit(a: int) -> int:  # samples the chunk from ``a`` may span
        return round(min(join_s, max(lead_s, RAMP * (a - start) / rate)) * rate)

    bounds = [start]
    # The first: the earliest pause after the lead (and after some speech, when the speech starts late).
    lo = max(round(lead_s * rate), start + shortest)
    hi = lo + round(lead_s * (LEAD_SLACK - 1) * rate)
    if end - hi > shortest:
        after = cuts[(cuts >= lo) & (cuts <= hi)]
        bounds.append(int(after[0]) if len(after) else quietest_sample(samples, rate, lo, hi))
    # The later ones: the latest pause within the limit.
    while end - bounds[-1] > (most := limit(bounds[-1])):
        a = bounds[-1]
        within = cuts[(cuts >= a + shortest) & (cuts <= a + most)]
        bounds.append(int(within[-1]) if len(within) else quietest_sample(samples, rate, a + most // 2, a + most))
    bounds.append(end)
    return [Chunk(a, b) for a, b in itertools.pairwise(bounds) if b > a]


def recognize_chunk(synth: Synthesizer, samples: NDArray, rate: int, chunk: Chunk, known: list[Word]) -> Transcription:
    """The words of one chunk of a stream in the stream's clock, the words before it as context (the recogniser hook)."""
    heard = synth.recognizer.transcribe(samples[chunk.start : chunk.end], rate, context=known)
    offset = chunk.start / rate
    return replace(heard, words=[Word(w.text, w.start + offset, w.end + offset) for w in heard.words])


def hear(synth: Synthesizer, audio: DecodedAudio, transcript: str | None, chunks: list[Chunk]) -> Iterator[Heard]:
    """The words of a take step by step: a given transcript aligned at once, else one speech chunk at a time."""
    if transcript:
        heard = synth.transcribe(audio, transcript)
        yield Heard(heard.english_words(), heard.words, math.inf, heard)
        return
    known: list[Word] = []
    for i, chunk in enumerate(chunks):
        heard = recognize_chunk(synth, audio.samples, audio.sample_rate, chunk, known)
        spoken = [w for w in heard.words if normalize_word(w.text)]
        known += spoken
        horizon = chunks[i + 1].start / audio.sample_rate if i + 1 < len(chunks) else math.inf
        yield Heard([w for w in heard.english_words() if normalize_word(w.text)], spoken, horizon, heard)
    if not chunks:
        yield Heard([], [], math.inf, Transcription([], None, None, synth.recognizer.engine))


# --- speech features, piece by piece as the batch analysis cuts them ------------------------------------------------

@dataclass
class FeatureTrack:
    """The batch run's speech features (``audio_features``), analysed in its 30 s pieces in a thread.

    Frame ``i`` is exact once the pieces around its time are analysed: ``ready`` frames so far. Until ``prefetch``
    only the pieces asked for are analysed: the first motion needs only the first piece, and the later ones would
    take a core from Whisper while the page is still short of motion (and from a browser drawing on the same machine).
    """

    samples: NDArray
    n_frames: int
    rate: int = DEFAULT_SAMPLE_RATE
    _pool: ThreadPoolExecutor = field(default_factory=lambda: ThreadPoolExecutor(max_workers=1))
    _starts: list[int] = field(default_factory=list)
    _futures: list[Future[tuple[NDArray, NDArray]]] = field(default_factory=list)
    _times: list[NDArray] = field(default_factory=list)
    _feats: list[NDArray] = field(default_factory=list)
    raw: NDArray = field(default_factory=lambda: np.zeros((0, 0), np.float32))
    ready: int = 0

    def __post_init__(self) -> None:
        self._y = np.asarray(self.samples, np.float32).reshape(-1)
        self._chunk, self._pad = int(CHUNK_S * self.rate), int(PAD_S * self.rate)
        self._starts = list(range(0, max(len(self._y), 1), self._chunk))
        self._submit(1)

    def _submit(self, count: int) -> None:
        """Have the first ``count`` pieces analysed (in order, in the thread)."""
        whole = len(self._y) <= self._chunk
        for start in self._starts[len(self._futures) : count]:
            self._futures.append(self._pool.submit(self._piece, self._y, start, self._chunk, self._pad, whole))

    def prefetch(self) -> None:
        """Analyse the remaining pieces in the thread from now on (once the page has motion to spare)."""
        self._submit(len(self._starts))

    def _piece(self, y: NDArray, start: int, chunk: int, pad: int, whole: bool) -> tuple[NDArray, NDArray]:
        lo = max(0, start - pad)
        t, f = analyse_piece(y[lo : start + chunk + pad], self.rate)
        t = t + lo / self.rate
        keep = np.ones(len(t), bool) if whole else (t >= start / self.rate) & (t < (start + chunk) / self.rate)
        return t[keep], f[keep]

    def wait(self, frames: int) -> int:
        """Analyse until at least ``frames`` frames are exact (or all are); returns how many are."""
        while self.ready < min(frames, self.n_frames) and len(self._times) < len(self._starts):
            i = len(self._times)
            self._submit(i + 1)
            t, f = self._futures[i].result()
            self._times.append(t)
            self._feats.append(f)
            src_t, src = np.concatenate(self._times), np.concatenate(self._feats)
            last = len(self._times) == len(self._starts)
            dst_t = np.arange(self.n_frames) / FPS
            # Interpolation between two pieces needs both: only frames up to the last analysed time are final.
            n = self.n_frames if last else int(np.searchsorted(dst_t, src_t[-1], side="right"))
            self.raw = np.stack([np.interp(dst_t[:n], src_t, src[:, c]) for c in range(src.shape[1])], axis=1)
            self.raw = self.raw.astype(np.float32)
            self.ready = n
        return self.ready

    def close(self) -> None:
        for fut in self._futures:
            fut.cancel()
        self._pool.shutdown(wait=True)


# --- the streamed run -------------------------------------------------------------------------------------------------

@dataclass
class _Stream:
    """The state of one streamed take between windows (frames are timeline frames of the take)."""

    synth: Synthesizer
    request: SynthesisRequest
    n_frames: int
    features: FeatureTrack
    publish: Publish
    progress: Progress | None
    words: list[Word] = field(default_factory=list)  # for the text models and retrieval
    spoken: list[Word] = field(default_factory=list)  # every word heard
    horizon: float = 0.0  # seconds: all words before it are known
    choice: StyleChoice | None = None
    clips: list[Clip] = field(default_factory=list)  # units settled on the timeline, in time order
    seamed: int = 0  # clips[:seamed] have their seams joined
    opened: bool = False  # clips[seamed] has its first seam (fading in) joined
    generated: int = 0  # frames drawn (plus what the last window drew past the end)
    published: int = 0
    pieces: int = 0
    first_piece_s: float | None = None
    judged: WindowCache = field(default_factory=dict)  # retrieval windows already asked about
    spent: dict[str, float] = field(default_factory=dict)  # seconds per stage
    t0: float = field(default_factory=time.perf_counter)

    def __post_init__(self) -> None:
        gen = self.synth.generator
        self.seed = gen.seed_features(self.request.seed_pose)
        self.rng = np.random.default_rng(self.request.seed)
        # The seams get their own random numbers: the windows then draw exactly the batch run's.
        self.seam_rng = np.random.default_rng([self.request.seed, 1])
        self.steps = self.request.steps or gen.cfg.sample_steps
        w, s = gen.cfg.window, gen.cfg.seed_frames
        # What the windows drew (seeds of the next ones), and the same with the seams joined; room for the last overrun.
        self.drawn = np.zeros((self.n_frames + w, gen.feature_dim), np.float32)
        self.joined = np.zeros_like(self.drawn)
        self.final = np.zeros((self.n_frames, gen.feature_dim), np.float32)
        joints = canonical_skeleton().num_joints
        self.root = np.zeros((self.n_frames, 3))  # the published motion
        self.rotations = np.zeros((self.n_frames, joints, 4))
        # What generation holds: the units' cores, of them the channels generate_around holds (the upper body).
        self.channels = upper_body_channels(canonical_skeleton())
        self.free = hold_channels(canonical_skeleton())  # of them, what a held pose leaves to the generator
        self.known = np.zeros_like(self.drawn)
        self.mask = np.zeros(self.drawn.shape, bool)
        self.step = w - s
        self.embedding = self.synth.encoder.embed([self.request.style])[0] if self.request.style else None

    def frontier(self, final: bool) -> int:
        """Frames before this one have every unit that can reach them known (the words of every retrieval window
        that could place one are heard); a unit found later starts at or after it."""
        if final or math.isinf(self.horizon):
            return self.n_frames
        open_from = self.horizon
        if self.words:
            open_from = min(open_from, self.words[max(0, len(self.words) - OPEN_WORDS)].start)
        return int(np.clip(math.floor((open_from - LOOKAHEAD_S) * FPS), 0, self.n_frames))

    def draw_frontier(self, final: bool) -> int:
        """What may be drawn: the frontier, but the first window waits only for ``LOOKAHEAD_S`` of words after it
        (a unit that would start in it past the frontier is left out: a later word might still outbid it)."""
        if self.generated or final or math.isinf(self.horizon):
            return self.frontier(final)
        heard = min(math.floor((self.horizon - LOOKAHEAD_S) * FPS), self.step, self.n_frames)
        return max(self.frontier(final), heard)

    def conditions(self) -> Conditions:
        """The conditions from what is known (the batch run's when everything is): frames past the words heard are zeros."""
        known = self.n_frames if math.isinf(self.horizon) else int(np.floor(self.horizon * FPS))
        raw = self.features.raw[: self.features.ready]
        n = min(known, len(raw))
        audio = np.zeros((self.n_frames, raw.shape[1]), np.float32)
        audio[:n] = hold_pauses(normalize(raw)[:n], speech_frames(self.words, n, FPS))
        text = frame_text_features(self.words, self.n_frames, FPS, self.synth.encoder) if self.words else None
        if self.choice is None:
            self.choice = choose_gamma(self.words, self.request.style, self.request.gamma, self.synth.encoder)
        gamma = 0.0 if self.choice.gamma is None else self.choice.gamma
        return Conditions(audio, text, self.embedding, gamma)

    def settle_units(self, frontier: int) -> None:
        """Units of the known words that start in undrawn frames before ``frontier`` join the timeline for good."""
        if not self.words:
            return
        first = self._first_open_word()
        feats = self.features.raw[: self.features.ready]
        found = self.synth.retriever.retrieve_features(self.words[first:], feats, self.judged)
        placements = [replace(p, word=p.word + first) for p in found]
        taken = [c.placement for c in self.clips]
        gap = self.synth.retriever.min_gap  # the retriever's own spacing between units
        new = [p for p in placements if self.generated <= round(p.start * FPS) < frontier
               and all(p.end + gap <= o.start or p.start >= o.end + gap for o in taken)]
        clips = place_clips(new, self.synth.library, self.synth.generator, self.n_frames, self.synth.seams.fade)
        self.clips = sorted([*self.clips, *clips], key=lambda c: c.start)
        n, dim = self.n_frames, self.synth.generator.feature_dim
        self.known[:n], self.mask[:n] = known_frames(self.clips, n, dim, self.channels, self.free)

    def _first_open_word(self) -> int:
        """The first word of the retrieval windows that can still place a unit in undrawn frames.

        Such a unit sits on a word after the drawn frames, and a window places its unit on one of its words.
        """
        drawn_s = self.generated / FPS
        i = next((k for k, w in enumerate(self.words) if w.start >= drawn_s), len(self.words))
        return max(0, i - OPEN_WORDS)

    def can_draw(self, frontier: int) -> bool:
        return self.generated < self.n_frames and (self.generated + self.step <= frontier or frontier >= self.n_frames)

    def draw(self, cond: Conditions) -> None:
        """The next window, drawn as the batch run draws it."""
        gen = self.synth.generator
        w, s = gen.cfg.window, gen.cfg.seed_frames
        delayed = cond.delayed(s)  # the window starting at run frame g - s starts at frame g of these
        g = self.generated
        known = np.zeros((w, gen.feature_dim), np.float32)
        mask = np.zeros((w, gen.feature_dim), bool)
        known[:s] = self.seed[-s:] if g == 0 else self.drawn[g - s : g]
        mask[:s] = True
        lo, hi = g, min(g + self.step, self.n_frames)
        held = self.mask[lo:hi]
        known[s : s + hi - lo] = np.where(held, self.known[lo:hi], known[s : s + hi - lo])
        mask[s : s + hi - lo] |= held
        win = gen.sample_window(known, mask, delayed, g, self.steps, self.rng)
        self.drawn[g : g + self.step] = win[s:]
        self.joined[g : g + self.step] = win[s:]
        self.generated = g + self.step

    def join(self, cond: Conditions) -> None:
        """Join each seam whose redraw window lies in drawn motion (eq. 25, then eq. 26), in time order.

        A unit's two seams are joined one at a time, so the frames up to where it fades out can be
        published before the motion after it is drawn (units last up to 20 s); the seams ready
        together are redrawn in one batch. The closing one waits for the whole unit: a part of it
        has no fade-out (it ends where the drawing does), and once done a unit is not visited again,
        so its frames drawn later would keep the drawn spine instead of the unit's torso lean.
        """
        drawn = min(self.generated, self.n_frames)
        sides: list[Clip] = []
        while self.seamed < len(self.clips):
            placed = self.clips[self.seamed]
            clip = self._as_generated(placed, drawn)
            if clip is None or (self.opened and len(clip.features) < len(placed.features)):
                break
            side = replace(clip, fade_out=0) if not self.opened else replace(clip, fade_in=0)
            if self._seam_reach(side) > drawn:
                break
            sides.append(side)
            if self.opened:
                self.clips[self.seamed] = clip
                self.seamed += 1
            self.opened = not self.opened
        if not sides:
            return
        faded = crossfade_seams(self.joined[: self.n_frames], sides)
        if self.synth.seams.resample:
            faded = resample_seams(self.synth.generator, cond, faded, sides, self.seed, self.synth.seams.resample_steps,
                                   self.seam_rng)
        for side in sides:
            a, b = _seam_span(side, self.n_frames)
            self.joined[a:b] = faded[a:b]

    def _as_generated(self, placed: Clip, drawn: int) -> Clip | None:
        """The unit as generate_around hands it to the seams, over the frames of it drawn so far.

        Its held poses given their share of the drawn motion (``enliven_holds``), its spine turned to lean as in
        the unit over the drawn hips (``keep_torso_lean``, also on the motion of its core), then the channels not
        held taken from the drawn motion (``adopt_generated``). All three are frame by frame, so a part of the
        unit gets what the whole one will; None before any is drawn.
        The motion is leaned over the whole unit's core only: a part drawn into the fade-out has no fade-out
        of its own, and the batch run cross-fades the unit out of motion it did not lean.
        """
        m = min(len(placed.features), drawn - placed.start)
        if m <= placed.fade_in:
            return None
        part = placed if m == len(placed.features) else replace(placed, features=placed.features[:m], fade_out=0)
        gen = self.synth.generator
        lively, parts = enliven_holds(gen, self.drawn[: self.n_frames], [part], canonical_skeleton())
        leaned, turned = keep_torso_lean(gen, lively, parts)
        a, b = part.core[0], min(part.core[1], placed.core[1])
        self.joined[a:b] = leaned[a:b]
        return adopt_generated(turned, leaned, self.channels)[0]

    def _seam_reach(self, side: Clip) -> int:
        """The frame (exclusive) up to which joining the seams of ``side`` reads the motion."""
        w, s = self.synth.generator.cfg.window, self.synth.generator.cfg.seed_frames
        reach = _seam_span(side, self.n_frames)[1]
        for r in seam_regions([side]):
            shifted = Region(max(r.start, 0) + s, r.stop + s)
            reach = max(reach, window_around(shifted, self.n_frames + s, w) + w - s)
        return min(reach, self.n_frames)

    def stable(self, final: bool, speaking: NDArray[np.bool_], fixed: NDArray[np.bool_]) -> int:
        """Frames before this one are final: joined, and settled (a frame away from speech and units with final motion
        on both sides; one where someone speaks or a unit holds is final as it is), nothing left to change them.

        ``speaking`` and ``fixed`` are the take's speech frames and the frames its units hold, as ``settle_pauses``
        gets them."""
        edge = min(self.generated, self.n_frames)
        if not final:
            # A unit still to come starts at the frontier and in undrawn frames; its seam reaches ``fade`` frames before it.
            edge = min(edge, max(self.frontier(final), self.generated) - self.synth.seams.fade)
        if self.seamed < len(self.clips):
            clip = self.clips[self.seamed]
            side = replace(clip, fade_out=0) if not self.opened else replace(clip, fade_in=0)
            edge = min(edge, _seam_span(side, self.n_frames)[0])
        if edge >= self.n_frames:
            return self.n_frames
        # The edge is negative before anything is drawn (a unit to come reaches ``fade`` frames before the frontier).
        edge = max(self.published, edge)
        # A frame that settling changes needs SETTLE_MARGIN frames of final motion after it; one where someone speaks
        # (or a unit holds) is final as it is. So the published motion reaches the edge through speech: the first piece
        # is then about 1 s longer, and the page plays it while the next chunk is recognised.
        start = max(self.published, edge - SETTLE_MARGIN)
        resting = np.flatnonzero(settling(speaking, fixed, FPS)[start:edge])
        return start + int(resting[0]) if len(resting) else edge

    def emit(self, final: bool) -> None:
        """Settle and publish every frame nothing can change any more."""
        n = self.n_frames
        speaking, fixed = speech_frames(self.spoken, n, FPS), held_mask(self.clips, n)
        a, stop = self.published, self.stable(final, speaking, fixed)
        if stop <= a:
            return
        lo, hi = max(0, a - SETTLE_MARGIN), min(n, stop + SETTLE_MARGIN)
        settled = settle_pauses(self.joined[lo:hi], speaking[lo:hi], fixed[lo:hi], FPS)
        self.final[a:stop] = settled[a - lo : stop - lo]
        piece = self.decode(a, stop)
        self.publish(Piece(self.pieces, a, n, piece, list(self.spoken), [c.placement for c in self.clips]))
        if self.first_piece_s is None:
            self.first_piece_s = time.perf_counter() - self.t0
        self.pieces += 1
        self.published = stop
        if not self.hungry():  # the page has a buffer: the spare core may analyse ahead
            self.features.prefetch()
        _report(self.progress, "generate", stop / n)

    def decode(self, a: int, stop: int) -> Motion:
        """The motion of final frames ``a .. stop``, its ground path going on from frame ``a - 1``'s; kept for the take."""
        if a == 0:
            pose = self.request.seed_pose
            start_xz = None if pose is None else resample(pose, FPS).root_positions[-1, [0, 2]]
            part = self.synth.generator.decode_motion(self.final[:stop], start_xz)
        else:
            # Decoded from the frame before: the path starts there (frame 0's step is not integrated).
            part = self.synth.generator.decode_motion(self.final[a - 1 : stop], self.root[a - 1, [0, 2]])
            part = Motion(part.skeleton, part.fps, part.root_positions[1:], part.rotations[1:], {})
        self.root[a:stop] = part.root_positions
        self.rotations[a:stop] = part.rotations
        return part

    def motion(self, meta: dict[str, Any]) -> Motion:
        """The finished take: the pieces laid end to end."""
        return Motion(canonical_skeleton(), FPS, self.root.copy(), self.rotations.copy(), meta)

    def advance(self, final: bool = False) -> None:
        """Everything the words and features known now allow: units, windows, seams, published frames."""
        if self.published == 0:  # words are in: the progress moves on from recognition before the first piece
            _report(self.progress, "retrieve", 0.0)
        frontier = self.draw_frontier(final)
        if frontier < self.n_frames:
            frontier = max(0, min(frontier, self.features.wait(frontier + SETTLE_MARGIN) - SETTLE_MARGIN))
        else:
            self.features.wait(self.n_frames)
        # Units settle only where no later word can change which ones win (the first window may be drawn before that).
        settled = min(frontier, self.frontier(final))
        self.timed("retrieve", lambda: self.settle_units(settled))
        cond = self.timed("generate", self.conditions)
        while self.can_draw(frontier):
            self.timed("generate", lambda: self.draw(cond))
            if self.hungry():
                self.timed("blend", lambda: self.join(cond))
                self.timed("blend", lambda: self.emit(final and not self.can_draw(frontier)))
        self.timed("blend", lambda: self.join(cond))
        self.timed("blend", lambda: self.emit(final))

    def hungry(self) -> bool:
        """Whether the published motion is less than ``HUNGRY_S`` ahead of where the page plays."""
        if self.first_piece_s is None:
            return True
        playing_at = time.perf_counter() - self.t0 - self.first_piece_s
        return self.published / FPS - playing_at < HUNGRY_S

    def timed(self, stage: str, work: Callable[[], T]) -> T:
        """``work()``, its seconds added to ``stage``'s (the stages overlap in a stream: each is the time spent in it)."""
        t = time.perf_counter()
        out = work()
        self.spent[stage] = self.spent.get(stage, 0.0) + time.perf_counter() - t
        return out


def synthesize_streamed(
    synth: Synthesizer, audio: DecodedAudio, request: SynthesisRequest, publish: Publish,
    progress: Progress | None = None, timings: dict[str, float] | None = None,
) -> SynthesisResult:
    """The take of ``Synthesizer.synthesize``, made window by window; ``publish`` gets each finished stretch."""
    if audio.sample_rate != DEFAULT_SAMPLE_RATE:
        raise SynthesisError(f"expected {DEFAULT_SAMPLE_RATE} Hz audio, got {audio.sample_rate} Hz")
    req = request.checked()
    timings = dict(timings or {})
    n_frames = frames_for(len(audio.samples), audio.sample_rate)
    _report(progress, "transcribe", 0.0)
    heard: queue.Queue[Heard | BaseException | None] = queue.Queue()
    first_heard: Transcription | None = None  # what the take records of its recognition
    heard_s: list[float] = []  # seconds each step of recognition took
    stop = threading.Event()

    # The chunks are cut here, before the feature thread starts: cut in the listening thread, their numpy calls
    # waited for the GIL behind librosa's (Whisper's first call started up to 0.17 s late in one profile).
    chunks = [] if req.transcript else stream_chunks(audio.samples, audio.sample_rate)

    def listen() -> None:
        try:
            clock = time.perf_counter()
            for h in hear(synth, audio, req.transcript, chunks):
                if stop.is_set():
                    return
                heard_s.append(time.perf_counter() - clock)
                heard.put(h)
                clock = time.perf_counter()
            heard.put(None)
        except BaseException as err:  # handed to the drawing thread, which raises it
            heard.put(err)

    # Recognition first: it needs only the recogniser, so the drawing models may still be loading (a fresh CLI).
    listener = threading.Thread(target=listen, name="stream-hear", daemon=True)
    listener.start()
    track = FeatureTrack(audio.samples, n_frames)
    try:
        run = _Stream(synth, req, n_frames, track, publish, progress)
        while (item := heard.get()) is not None:
            if isinstance(item, BaseException):
                raise item
            run.words = sorted([*run.words, *item.words], key=lambda w: w.start)
            run.spoken = sorted([*run.spoken, *item.spoken], key=lambda w: w.start)
            run.horizon = item.horizon
            if first_heard is None or (not first_heard.words and item.transcription.words):
                first_heard = item.transcription
            run.advance()
        run.horizon = math.inf
        run.advance(final=True)
    finally:
        stop.set()
        track.close()
        listener.join(timeout=60.0)
    steps = req.steps or synth.generator.cfg.sample_steps
    choice = run.choice or StyleChoice(None, "")
    meta = {
        "generator": "diffusion+retrieval", "style_prompt": req.style, "inverted_prompt": choice.inverted_prompt,
        "seed": req.seed, "steps": steps, "transcript": "aligned" if req.transcript else "recognised",
        "audio_seconds": round(audio.duration, 3), "streamed": True,
        **(first_heard.metadata() if first_heard is not None else {}),
    }
    motion = run.motion(meta)
    timings |= {stage: round(run.spent.get(stage, 0.0), 4) for stage in ("retrieve", "generate", "blend")}
    timings["transcribe"] = round(sum(heard_s), 4)
    timings["first_piece"] = round(run.first_piece_s or 0.0, 4)
    timings["stream"] = round(time.perf_counter() - run.t0, 4)
    _report(progress, "blend", 1.0)
    kept = [c.placement for c in run.clips]
    return SynthesisResult(motion, run.spoken, kept, choice.gamma, choice.inverted_prompt, timings, audio, req)


def _seam_span(clip: Clip, n_frames: int) -> tuple[int, int]:
    """Frames joining ``clip``'s seams may change: its cross-fades and the regions eq. 26 redraws."""
    ends = [(r.start, r.stop) for r in seam_regions([clip])]
    ends += [(clip.start, clip.start + clip.fade_in)] if clip.fade_in else []
    ends += [(clip.stop - clip.fade_out, clip.stop)] if clip.fade_out else []
    if not ends:
        return n_frames, 0
    return max(0, min(a for a, _ in ends)), min(n_frames, max(b for _, b in ends))


def _word_docs(words: list[Word]) -> list[dict[str, Any]]:
    return [{"word": w.text, "start": round(w.start, 3), "end": round(w.end, 3)} for w in words]


def _segment_docs(placements: list[Placement]) -> list[dict[str, Any]]:
    return [{"unit": p.unit, "type": p.type, "start": round(p.start, 3), "end": round(p.end, 3), "score": round(p.score, 4),
             "word": p.word_text} for p in placements]


def _report(progress: Progress | None, stage: str, fraction: float) -> None:
    if progress is not None:
        progress(stage, float(np.clip(fraction, 0.0, 1.0)))


__all__ = ["Heard", "Piece", "drawing_threads", "hear", "recognize_chunk", "stream_chunks", "synthesize_streamed"]
