"""Live mode: speech in as it is spoken, motion out a fixed delay behind it (the engine; the web side is server/).

Decision: live motion is the streamed take's drawing with the future cut off. Each draw is one
``Generator.sample_window`` seeded by the last frames drawn before it (as ``pipeline.stream``
draws), over the frames whose audio has arrived; the window's frames after them are drawn with
the pause condition and thrown away. How many new frames a draw keeps is not fixed: the one
drawing thread serves every session, earliest deadline first, and takes all the frames a session
has ready, so with more sessions each draw keeps more and the draws per second stay what the CPU
affords (measured in benchmarks/bench_live.py, figures in docs/LIVE.md). Words are recognised
beside it on a rolling window by a second thread, round robin over the sessions; a unit retrieved
on them is placed only if it can still start, in frames not yet drawn, before its word: a unit
found later than its one-third point would allow starts at the first undrawn frame, one found
after its word is left out, and the rhythm goes on.

What differs from a take made from the same audio afterwards (docs/LIVE.md):
- the speech features are standardised over the last ``norm_s`` seconds heard, not the whole take;
- where someone speaks comes from voice activity (Silero, as the recogniser's), not from words,
  which come too late for the frames they fall on;
- the text condition carries the words recognised before a frame is drawn (at the default delay:
  almost none), the automatic gamma is chosen from the style command alone;
- seams are cross-faded (eq. 25) but not redrawn (eq. 26: it needs the motion after a seam);
- pauses settle against the motion drawn so far only (the slow average is one-sided at the end);
- fewer DDIM steps (``LiveConfig.steps``).

Memory is bounded whatever the session's length: audio, features, speech spans and motion are
kept for rolling windows only; what a take needs of the whole session goes to disk as it comes
(a ``TakeSink``) and the words and units, a few per second, are bounded by ``max_seconds``.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE
from gesticulate.audio.features import FEATURE_DIM, audio_features, normalize
from gesticulate.blending.clips import Clip, adopt_generated, held_mask, known_frames
from gesticulate.blending.crossfade import crossfade_seams, fade_weights
from gesticulate.blending.holds import enliven_holds, hold_channels
from gesticulate.constants import FPS
from gesticulate.diffusion.representation import upper_body_channels
from gesticulate.diffusion.sampler import Conditions
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.motion.filters import smooth_in_time
from gesticulate.motion.motion import Motion
from gesticulate.pipeline.compose import keep_torso_lean, place_clips
from gesticulate.pipeline.conditions import choose_gamma, hold_pauses, speech_frames
from gesticulate.pipeline.pauses import settle_pauses
from gesticulate.pipeline.stream import OPEN_WORDS, SETTLE_MARGIN
from gesticulate.pipeline.synthesize import MAX_STYLE_CHARS, Synthesizer, frames_for
from gesticulate.retrieval.inference import Placement
from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.frames import frame_text_features
from gesticulate.transcript.words import Word, normalize_word

log = logging.getLogger("gesticulate.live")
Array = NDArray[np.float32]
RATE = DEFAULT_SAMPLE_RATE
# Feature pieces start on a multiple of this many samples (0.1 s = 3 frames), so their frames fall on the session's.
_ALIGN = RATE * 3 // int(FPS)


@dataclass(frozen=True)
class LiveConfig:
    """How live sessions are drawn; the defaults are what docs/LIVE.md measured."""

    delay_s: float = 1.3  # the character moves this far behind the voice (the page's playback delay)
    steps: int = 8  # DDIM steps per draw (the batch takes use the model's 20; measured in docs/LIVE.md)
    hurry_steps: int = 4  # ... for a draw that starts too late to finish by its first frame's deadline
    follow_plan: bool = True  # fade each draw in from what the one before drew past its frames (LiveSession._follow_plan)
    min_hop_frames: int = 15  # a draw keeps at least this many new frames (0.5 s): a draw costs the same for 1 or 110
    lookahead_s: float = 0.08  # audio a frame's features need after it (librosa's centred 1024-sample frames)
    context_s: float = 0.25  # audio analysed before the first new frame (librosa's frames reach 64 ms back)
    norm_s: float = 30.0  # features are standardised over this much of the latest speech
    vad_context_s: float = 2.0  # audio voice activity is judged on before the new frames
    # Whisper reads 30 s whatever it is given, so a pass costs about the same for 1 s or 20 s (~1.5 s of a core).
    asr_window_s: float = 20.0  # the longest stretch one pass reads (older unheard speech is skipped)
    asr_min_new_s: float = 1.5  # a pass waits for at least this much audio after the last one
    asr_tail_s: float = 0.6  # words ending this close to the end of a pass are heard again, unless the end is silent
    asr_overlap_s: float = 0.3  # a pass starts this far before the end of the last word settled
    history_s: float = 4.0  # motion kept behind the drawing frontier (seeds, pause settling)
    max_seconds: float = 600.0

    def __post_init__(self) -> None:
        if not (0.2 <= self.delay_s <= 10.0 and 1 <= self.steps <= 200 and self.hurry_steps >= 1 and self.max_seconds > 0):
            raise ValueError("delay_s must lie in [0.2, 10], steps in 1..200, hurry_steps >= 1, max_seconds > 0")


@dataclass(frozen=True)
class LiveRequest:
    """What a person asks for when a session starts."""

    style: str = ""
    seed: int = 0
    save: bool = True

    def checked(self) -> LiveRequest:
        return LiveRequest(" ".join(self.style.split())[:MAX_STYLE_CHARS], int(self.seed), bool(self.save))


# --- bounded buffers --------------------------------------------------------------------------------------------------

class Ring:
    """The last ``capacity`` rows of an ever-growing (N, ...) array, addressed by absolute row number."""

    def __init__(self, capacity: int, row_shape: tuple[int, ...] = (), dtype: Any = np.float32) -> None:
        self._buf = np.zeros((capacity, *row_shape), dtype)
        self.total = 0  # rows ever appended

    @property
    def start(self) -> int:
        """The oldest absolute row still held."""
        return max(0, self.total - len(self._buf))

    def append(self, rows: NDArray) -> None:
        rows = rows[-len(self._buf) :]
        n, cap = len(rows), len(self._buf)
        at = (self.total + (len(rows) - n)) % cap
        first = min(n, cap - at)
        self._buf[at : at + first] = rows[:first]
        self._buf[: n - first] = rows[first:]
        self.total += n

    def get(self, a: int, b: int) -> NDArray:
        """Rows ``a .. b`` (absolute; clipped to what is held)."""
        a, b = max(a, self.start), min(b, self.total)
        if b <= a:
            return self._buf[:0].copy()
        cap = len(self._buf)
        idx = np.arange(a, b) % cap
        return self._buf[idx]


class TakeSink(Protocol):
    """Where a session's audio and motion go as they come, when its take is to be saved (server/live_process.py)."""

    def audio(self, pcm: bytes) -> None: ...

    def motion(self, piece: Motion) -> None: ...


# --- one session ------------------------------------------------------------------------------------------------------

@dataclass
class Drawn:
    """Frames ``start ..`` of a session, ready to send."""

    start: int
    motion: Motion

    def frames(self) -> list[dict[str, Any]]:
        frames: list[dict[str, Any]] = motion_to_json(self.motion)["frames"]
        return frames


@dataclass
class LiveSession:
    """The state of one live session. ``feed`` is called by the reader, ``draw`` by the drawing thread and ``hear`` by
    the recognition thread; the lock guards what they share (audio, words, units), never the model calls."""

    synth: Synthesizer
    request: LiveRequest
    config: LiveConfig = field(default_factory=LiveConfig)
    writer: TakeSink | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    words: list[Word] = field(default_factory=list)  # every word recognised (bounded by max_seconds)
    placements: list[Placement] = field(default_factory=list)  # every unit placed
    started: float | None = None  # monotonic time of the first sample: the clock deadlines count from
    stopping: bool = False
    drawn_to: int = 0  # frames drawn and handed out
    drawing_to: int = 0  # frames the draw in progress will have drawn (units may start from here on)
    heard_to: int = 0  # samples the recogniser has settled (its next pass starts here)
    last_heard: float = 0.0  # monotonic time of the last recognition pass
    timings: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        cfg, gen = self.config, self.synth.generator
        self.request = self.request.checked()
        ring_s = max(cfg.asr_window_s, cfg.context_s + cfg.vad_context_s) + 8.0
        self.audio = Ring(int(ring_s * RATE))
        self.raw = Ring(int(cfg.norm_s * FPS), (FEATURE_DIM,))  # raw speech features of the latest frames
        self.spans: list[tuple[float, float]] = []  # voice activity (session seconds) over the rolling windows
        self.clips: list[Clip] = []  # placed units not yet fully drawn
        w, s = gen.cfg.window, gen.cfg.seed_frames
        self.window, self.seed_frames = w, s
        self.tail = gen.seed_features(None)  # the last ``s`` frames drawn: the next window's seed
        self.plan = np.zeros((0, gen.feature_dim), np.float32)  # what the last window drew after its kept frames
        history = int(cfg.history_s * FPS)
        self.joined = Ring(history, (gen.feature_dim,))  # drawn, units joined, pauses not settled
        # As the windows drew it, back to the start of the longest unit that can still be drawing (a held pose
        # counts its turn from the drawn frame where it began to hold, ``blending.holds``).
        longest = max((u.frames for u in self.synth.library.units), default=0)
        self.drawn = Ring(history + longest, (gen.feature_dim,))
        self.speaking = Ring(history, (), bool)
        self.fixed = Ring(history, (), bool)
        self.root_xz: NDArray | None = None  # the ground position of the last frame sent
        self._last_final = np.zeros(gen.feature_dim, np.float32)  # the last frame sent, settled (its features)
        self.rng = np.random.default_rng(self.request.seed)
        self.channels = upper_body_channels(canonical_skeleton())
        self.free = hold_channels(canonical_skeleton())  # of them, what a held pose leaves to the generator
        style = self.request.style
        self.embedding = self.synth.encoder.embed([style])[0] if style else None
        # Eq. 24 reads the transcript, which a live session does not have yet: the style command alone.
        choice = choose_gamma([], style, None, self.synth.encoder)
        self.gamma, self.inverted_prompt = choice.gamma, choice.inverted_prompt
        self.max_samples = int(cfg.max_seconds * RATE)

    # --- input (the reader's thread) ------------------------------------------------------------------------------

    def feed(self, pcm: bytes) -> int:
        """Append s16le mono samples; returns how many were kept (none past ``max_seconds``)."""
        room = max(0, self.max_samples - self.audio.total) * 2
        pcm = pcm[: room - room % 2] if len(pcm) > room else pcm[: len(pcm) - len(pcm) % 2]
        if not pcm:
            return 0
        x = np.frombuffer(pcm, "<i2").astype(np.float32) / 32768.0
        with self.lock:
            if self.started is None:
                self.started = time.monotonic()
            self.audio.append(x)
            if self.writer is not None:
                self.writer.audio(pcm)
        return len(x)

    @property
    def samples(self) -> int:
        return self.audio.total

    def ready_frames(self) -> int:
        """Frames whose features the audio received so far settles (all of it once the person stopped)."""
        n = self.audio.total
        if self.stopping:
            return frames_for(n, RATE) if n else 0
        return max(0, math.floor((n / RATE - self.config.lookahead_s) * FPS))

    def deadline(self) -> float:
        """Monotonic time by which the next frame to draw must be on its way (inf before any audio)."""
        if self.started is None:
            return math.inf
        return self.started + self.drawn_to / FPS + self.config.delay_s

    def can_draw(self, lead_s: float = math.inf) -> bool:
        """Whether to draw now: at least ``min_hop_frames`` are ready (any, once stopped) and the next frame is due on
        its way within ``lead_s`` (or a whole window's worth is ready). Drawing as late as that leaves the recogniser
        the most time to find units, and makes each draw keep the most frames (a draw costs the same for 1 or 110)."""
        ready = self.ready_frames()
        new = ready - self.drawn_to
        if new <= 0:
            return False
        if self.stopping:
            return True
        if new < self.config.min_hop_frames:
            return False
        return new >= self.window - self.seed_frames or time.monotonic() >= self.deadline() - lead_s

    def can_analyse(self) -> bool:
        return self.ready_frames() - self.raw.total >= self.config.min_hop_frames

    # --- drawing (the drawing thread) -------------------------------------------------------------------------------

    def draw(self, hurry: bool = False, lead_s: float = math.inf) -> Drawn | None:
        """The next frames: every frame ready, at most ``window - seed``, and of them only those due within ``lead_s``
        and a hop from now (a long delay then still draws in hops, just in time: the recogniser's words can place
        units in the frames after them); ``hurry``: with ``hurry_steps``."""
        g = self.drawn_to
        stop = self.ready_frames()
        if stop <= g:
            return None
        t0 = time.perf_counter()
        stop = min(stop, g + self.window - self.seed_frames)
        if self.started is not None and not self.stopping and math.isfinite(lead_s):
            due = (time.monotonic() + lead_s - self.started - self.config.delay_s) * FPS + self.config.min_hop_frames
            stop = min(stop, max(g + self.config.min_hop_frames, math.ceil(due)))
        with self.lock:
            self.drawing_to = stop
            clips = [c for c in self.clips if c.stop > g]
        self.analyse()
        cond = self._conditions(g)
        t1 = time.perf_counter()
        gen = self.synth.generator
        w, s = self.window, self.seed_frames
        lo = g - s
        # A local timeline from the earliest unit still drawn to the last frame any of them or the window reaches.
        base = min([lo, *(c.start for c in clips)])
        end = max([lo + w, *(c.stop for c in clips)])
        local = [replace(c, start=c.start - base) for c in clips]
        known_all, mask_all = known_frames(local, end - base, gen.feature_dim, self.channels, self.free)
        known = known_all[lo - base : lo - base + w].copy()
        mask = mask_all[lo - base : lo - base + w].copy()
        known[:s], mask[:s] = self.tail, True
        steps = min(self.config.hurry_steps, self.config.steps) if hurry else self.config.steps
        win = gen.sample_window(known, mask, cond, 0, steps, self.rng)
        t2 = time.perf_counter()
        win = self._follow_plan(win, g, stop, mask)
        self.tail = win[stop - lo - s : stop - lo].copy()
        self.plan = win[stop - lo :].copy()
        timeline = np.zeros((end - base, gen.feature_dim), np.float32)
        before = self.drawn.get(base, g)
        timeline[g - base - len(before) : g - base] = before
        timeline[lo - base + s : lo - base + w] = win[s:]
        self.drawn.append(win[s : s + stop - g])
        if local:
            # As pipeline.stream joins a unit: its held poses given their share of the drawn motion, its spine
            # leaned over the drawn hips, its other channels the drawn ones, then the cross-fades at its ends (eq. 25).
            lively, local = enliven_holds(gen, timeline, local, canonical_skeleton())
            leaned, turned = keep_torso_lean(gen, lively, local)
            timeline = crossfade_seams(leaned, adopt_generated(turned, leaned, self.channels))
        fixed = held_mask(local, end - base)[g - base : stop - base]
        new = self._smoothed_edge(g, timeline[g - base : stop - base], fixed)
        motion = self._settled(g, new, self._speaking(g, stop), fixed)
        with self.lock:
            self.drawn_to = stop
            self.clips = [c for c in self.clips if c.stop > stop]
            if self.writer is not None:
                self.writer.motion(motion)
        for stage, seconds in (("features", t1 - t0), ("sample", t2 - t1), ("join", time.perf_counter() - t2)):
            self.timings[stage] = self.timings.get(stage, 0.0) + seconds
        self.timings["draws"] = self.timings.get("draws", 0) + 1
        self.timings["hurried"] = self.timings.get("hurried", 0) + int(hurry)
        return Drawn(g, motion)

    def _smoothed_edge(self, g: int, new: Array, held: NDArray[np.bool_]) -> Array:
        """The new frames low-passed as the sampler smooths a window, across the join with the frames before them
        (the plan after them as the right-hand context); held frames stay as given."""
        sigma = self.synth.generator.cfg.smooth_frames
        r = int(np.ceil(3 * sigma))
        before = self.joined.get(max(self.joined.start, g - r), g)
        x = np.concatenate([before, new, self.plan[:r]])
        smooth = smooth_in_time(x[None], sigma)[0, len(before) : len(before) + len(new)].astype(np.float32)
        return np.where(held[:, None], new, smooth)

    def _follow_plan(self, win: Array, g: int, stop: int, held: NDArray[np.bool_]) -> Array:
        """The new frames faded from what the window before drew for them (its plan) into what this one draws.

        A window's first frames after its seed turn towards the gesture it starts, so a window every
        0.5 s would turn every 0.5 s (measured: wrist acceleration 830 cm/s^2 with draws of 15 frames, 440
        with 110, the batch take 360); faded, the motion goes on from the plan and arrives at the new draw.
        Held frames (a unit's core) stay as given.
        """
        n = min(stop - g, len(self.plan))
        if n <= 0 or not self.config.follow_plan:
            return win
        s = self.seed_frames
        a = fade_weights(n)[:, None]  # 0 -> 1: from the plan to the new draw
        out = win.copy()
        part = out[s : s + n]
        out[s : s + n] = np.where(held[s : s + n], part, (1.0 - a) * self.plan[:n] + a * part)
        return out

    def analyse(self) -> None:
        """Speech features and voice activity of every frame ready (ahead of the drawing: units are retrieved on them)."""
        cfg = self.config
        have, stop = self.raw.total, self.ready_frames()
        if stop <= have:
            return
        with self.lock:
            a = max(int((have / FPS - cfg.context_s) * RATE), self.audio.start, 0)
            a = -(-a // _ALIGN) * _ALIGN  # a session fallen behind its ring skips what it lost
            b = min(self.audio.total, math.ceil((stop / FPS + cfg.lookahead_s) * RATE))
            y = self.audio.get(a, b)
        first = a * int(FPS) // RATE  # the session frame at the piece's first sample
        if len(y) == 0 or first >= stop:
            new = np.zeros((stop - have, FEATURE_DIM), np.float32)
        else:
            feats = audio_features(y, RATE, FPS, stop - first)  # frames first .. stop (the last ones held at the end)
            lost = np.zeros((max(0, first - have), FEATURE_DIM), np.float32)
            new = np.concatenate([lost, feats[max(0, have - first) :]])
            self._hear_voice(a, y, (stop - have) / FPS)
        with self.lock:
            self.raw.append(new)

    def _hear_voice(self, a: int, y: NDArray, new_s: float) -> None:
        """Voice activity over the end of the piece (``vad_context_s`` before its new frames), merged into ``spans``."""
        from faster_whisper.vad import VadOptions, get_speech_timestamps

        cut = max(0, len(y) - int((self.config.vad_context_s + new_s) * RATE))
        part = np.ascontiguousarray(y[cut:], np.float32)
        if len(part) < 512:
            return
        found = get_speech_timestamps(part, VadOptions(threshold=0.5, min_silence_duration_ms=300, speech_pad_ms=100), RATE)
        t0 = (a + cut) / RATE
        spans = [(s0, s1) for s0, s1 in self.spans if s1 < t0]
        spans += [(t0 + c["start"] / RATE, t0 + c["end"] / RATE) for c in found]
        horizon = t0 - self.config.norm_s
        self.spans = [(s0, s1) for s0, s1 in spans if s1 >= horizon]

    def _speaking(self, lo: int, stop: int) -> NDArray[np.bool_]:
        """Frames ``lo .. stop`` near speech (padded as words are: conditions.SPEECH_PAD_S)."""
        spans = [Word("", s0 - lo / FPS, s1 - lo / FPS) for s0, s1 in self.spans]
        return speech_frames(spans, stop - lo, FPS)

    def _conditions(self, g: int) -> Conditions:
        """The window's conditions: frame ``i`` is session frame ``g - seed + i``; the pause value after what is heard."""
        w, s = self.window, self.seed_frames
        lo = g - s
        first, last = self.raw.start, self.raw.total
        raw = self.raw.get(first, last)
        speaking = self._speaking(first, last)
        held = hold_pauses(normalize(raw), speaking) if len(raw) else np.zeros((0, FEATURE_DIM), np.float32)
        quiet = held[~speaking].mean(axis=0) if (~speaking).any() else np.zeros(FEATURE_DIM, np.float32)
        audio = np.repeat(quiet[None], w, axis=0).astype(np.float32)
        audio[: max(0, min(w, first - lo))] = 0.0  # before the session (the first window's seed): as Conditions.delayed
        a, b = max(lo, first), min(lo + w, last)
        if b > a:
            audio[a - lo : b - lo] = held[a - first : b - first]
        with self.lock:
            words = [Word(x.text, x.start - lo / FPS, x.end - lo / FPS) for x in self.words if x.end > lo / FPS]
        text = frame_text_features(words, w, FPS, self.synth.encoder) if words else None
        return Conditions(audio, text, self.embedding, 0.0 if self.gamma is None else self.gamma)

    def _settled(self, g: int, new: Array, speaking: NDArray[np.bool_], fixed: NDArray[np.bool_]) -> Motion:
        """The new frames with their pauses settled against the motion before them and the plan after them, decoded.

        The plan stands in for the motion still to come (the slow average is centred): without it each draw's
        last frames settled towards a one-sided average that the next draw's first frames no longer see.
        """
        h0 = self.joined.start
        ahead = self.plan[:SETTLE_MARGIN]
        stop = g + len(new)
        feats = np.concatenate([self.joined.get(h0, g), new, ahead])
        speak = np.concatenate([self.speaking.get(h0, g), speaking, self._speaking(stop, stop + len(ahead))])
        hold = np.concatenate([self.fixed.get(h0, g), fixed, np.zeros(len(ahead), bool)])
        settled = settle_pauses(feats, speak, hold, FPS)[len(feats) - len(ahead) - len(new) : len(feats) - len(ahead)]
        self.joined.append(new)
        self.speaking.append(speaking)
        self.fixed.append(fixed)
        gen = self.synth.generator
        if self.root_xz is None:
            motion = gen.decode_motion(settled)
        else:
            # Decoded from the frame before: the ground path goes on from it (frame 0's step is not integrated).
            before = self._last_final[None]
            part = gen.decode_motion(np.concatenate([before, settled]), self.root_xz)
            motion = Motion(part.skeleton, part.fps, part.root_positions[1:], part.rotations[1:], {})
        self._last_final = settled[-1]
        self.root_xz = motion.root_positions[-1, [0, 2]]
        return motion

    # --- recognition (the recognition thread) ---------------------------------------------------------------------

    def wants_hearing(self) -> bool:
        with self.lock:
            new = self.audio.total - self.heard_to
        return new > 0 and (self.stopping or new >= self.config.asr_min_new_s * RATE)

    def hear(self) -> tuple[list[Word], list[Placement]]:
        """One recognition pass over the speech not yet settled; returns the new words and the units placed on them."""
        cfg = self.config
        t0 = time.perf_counter()
        with self.lock:
            end = self.audio.total
            # From a little before the last word heard: its end time may be late, and a cut first word is misheard.
            start = max(self.heard_to - int(cfg.asr_overlap_s * RATE), end - int(cfg.asr_window_s * RATE), self.audio.start, 0)
            y = self.audio.get(start, end)
            known = self.words[-40:]
            final = self.stopping
        self.last_heard = time.monotonic()
        if len(y) < RATE // 4:
            with self.lock:
                self.heard_to = end
            return [], []
        heard = self.synth.recognizer.recognize_chunk(y, RATE, start / RATE, known)
        after = known[-1].end if known else 0.0
        heard = [w for w in heard if normalize_word(w.text) and (w.start + w.end) / 2 >= after]  # not the overlap's
        settle_at = end / RATE - (0.0 if final or _silent_end(y, cfg.asr_tail_s) else cfg.asr_tail_s)
        new = [w for w in heard if w.end <= settle_at]
        if final:
            settled = end
        elif new:
            settled = int(new[-1].end * RATE)
        elif heard:
            settled = start  # speech at the end only: heard whole next time
        else:
            settled = max(start, end - int(cfg.asr_tail_s * RATE))
        with self.lock:
            self.heard_to = max(self.heard_to, settled)
            self.words += new
        self.timings["hear_s"] = self.timings.get("hear_s", 0.0) + time.perf_counter() - t0
        placed = self._place(new) if new and not final else []
        return new, placed

    def _place(self, new: list[Word]) -> list[Placement]:
        """Units of the open words that can still start, before their word, in frames not yet drawn."""
        with self.lock:
            said = self.words[-(len(new) + OPEN_WORDS) :]
            lo = max(self.raw.start, int(said[0].start * FPS) - 1)
            feats = self.raw.get(lo, self.raw.total)
            taken = list(self.placements)
        if len(feats) < 8:
            return []
        shift = lo / FPS
        local = [Word(w.text, w.start - shift, w.end - shift) for w in said]
        found = self.synth.retriever.retrieve_features(local, feats)
        first_new = len(said) - len(new)
        gap = self.synth.retriever.min_gap
        placed: list[Placement] = []
        with self.lock:
            frontier = self.drawing_to
            for p in found:
                if p.word < first_new:
                    continue  # a word heard before: its chance has passed
                word = said[p.word]
                start = max(p.start + shift, (frontier + 1) / FPS)
                if start >= word.start:
                    continue  # would start after its word: the rhythm goes on
                q = replace(p, start=start, end=start + (p.end - p.start), word=len(self.words) - len(said) + p.word)
                if not all(q.end + gap <= o.start or q.start >= o.end + gap for o in [*taken, *placed]):
                    continue
                horizon = round(q.end * FPS) + self.window
                clips = place_clips([replace(q, start=round(q.start * FPS) / FPS)], self.synth.library, self.synth.generator,
                                    horizon, self.synth.seams.fade)
                if not clips or clips[0].start < self.drawing_to:
                    continue
                self.clips.append(clips[0])
                placed.append(q)
            self.placements += placed
        return placed

    # --- the end ------------------------------------------------------------------------------------------------------

    def done_drawing(self) -> bool:
        return self.stopping and self.drawn_to >= self.ready_frames()

    def done_hearing(self) -> bool:
        with self.lock:
            return self.stopping and self.heard_to >= self.audio.total

    def take_document(self) -> dict[str, Any]:
        """What the take records beside its motion: words, units, style, timings."""
        asr = getattr(self.synth.recognizer, "engine", "unknown")
        meta = {"generator": "diffusion+retrieval", "live": True, "style_prompt": self.request.style,
                "inverted_prompt": self.inverted_prompt, "seed": self.request.seed, "steps": self.config.steps,
                "delay_s": self.config.delay_s, "transcript": "recognised", "asr": asr,
                "audio_seconds": round(self.audio.total / RATE, 3)}
        return {"words": word_docs(self.words), "segments": segment_docs(self.placements), "gamma": self.gamma, "meta": meta}


def _silent_end(y: NDArray, tail_s: float) -> bool:
    """Whether nobody speaks in the last ``tail_s`` of ``y`` (Silero, on its last second)."""
    from faster_whisper.vad import VadOptions, get_speech_timestamps

    part = np.ascontiguousarray(y[-RATE:], np.float32)
    found = get_speech_timestamps(part, VadOptions(threshold=0.5, min_silence_duration_ms=100, speech_pad_ms=0), RATE)
    return not any(c["end"] > len(part) - tail_s * RATE for c in found)


# --- every session of a process: one drawing thread, one recognition thread -------------------------------------------

# A draw starts at least this long before its first frame is due, plus 1.5 times a recent draw's time for each session
# (their draws may all come first): on a busy machine one draw can take twice the usual.
DRAW_MARGIN_S = 0.4
HOLD_HEARING_S = 1.0  # recognition pauses this long after a draw that started with less than DRAW_MARGIN_S to spare
Emit = Callable[[str, str, dict[str, Any]], None]  # session id, kind ("frames", "words", "segments", "end"), message
Save = Callable[["LiveSession"], dict[str, Any]]  # writes a finished session's take; the ``end`` message's fields


class LiveEngine:
    """Runs the live sessions of one process.

    One thread draws for every session (earliest deadline first), one recognises for every session
    (the one that waited longest first), one saves finished takes; a stopping session goes first
    in each. ``emit`` is called from those threads with each message; ``end`` is a session's last.
    """

    def __init__(self, synth: Synthesizer, config: LiveConfig, emit: Emit, save: Save) -> None:
        self.synth, self.config, self.emit, self.save = synth, config, emit, save
        self._sessions: dict[str, LiveSession] = {}
        self._listening: dict[str, bool] = {}  # False once nobody reads a session's messages
        self._saving: list[tuple[str, LiveSession]] = []
        self._cond = threading.Condition()
        self._closed = False
        self._draw_s = 0.25  # a draw's recent seconds (a moving average), for how early draws start
        self._hold_hearing_until = 0.0  # recognition waits while the drawing runs late (frames have deadlines, words not)
        self._threads = [threading.Thread(target=self._guard, args=(fn,), name=name, daemon=True)
                         for name, fn in (("live-draw", self._draw_loop), ("live-hear", self._hear_loop),
                                          ("live-save", self._save_loop))]
        for t in self._threads:
            t.start()

    @property
    def sessions(self) -> int:
        """Sessions open or still being saved."""
        with self._cond:
            return len(self._sessions) + len(self._saving)

    def open(self, sid: str, request: LiveRequest, sink: TakeSink | None = None) -> LiveSession:
        session = LiveSession(self.synth, request, self.config, sink)
        with self._cond:
            self._sessions[sid] = session
            self._listening[sid] = True
        return session

    def feed(self, sid: str, pcm: bytes) -> None:
        with self._cond:
            session = self._sessions.get(sid)
        if session is not None and not session.stopping:
            session.feed(pcm)
            with self._cond:
                self._cond.notify_all()

    def stop(self, sid: str, listening: bool = True) -> None:
        """The person stopped (``listening``) or the connection is gone: finish, save if asked, then ``end``."""
        with self._cond:
            session = self._sessions.get(sid)
            if session is None:
                return
            self._listening[sid] = listening
            with session.lock:
                session.stopping = True
            self._cond.notify_all()
        self._maybe_save(sid, session)

    def close(self) -> None:
        """Stop the threads; sessions still open are dropped unsaved."""
        with self._cond:
            self._closed = True
            self._sessions.clear()
            self._cond.notify_all()
        for t in self._threads:
            t.join(timeout=10.0)

    def _heard(self, sid: str) -> bool:
        with self._cond:
            return self._listening.get(sid, False)

    def _guard(self, loop: Callable[[], None]) -> None:
        try:
            loop()
        except Exception:  # a bug: every session ends with an error instead of hanging
            log.exception("live engine thread failed")
            with self._cond:
                ids = list(self._sessions)
                self._sessions.clear()
                self._closed = True
                self._cond.notify_all()
            for sid in ids:
                self.emit(sid, "end", {"saved": False, "error": "the live engine failed (see the server log)"})

    def _lead_s(self) -> float:
        """How long before its deadline a session's next draw starts: the draws of every session may come first."""
        with self._cond:
            n = len(self._sessions)
        return DRAW_MARGIN_S + 1.5 * n * self._draw_s

    def _draw_loop(self) -> None:
        while True:
            lead = self._lead_s()
            with self._cond:
                work: list[tuple[int, float, str, LiveSession]] = []
                while not self._closed and not work:
                    for sid, s in self._sessions.items():
                        if s.can_draw(lead):
                            work.append((0 if s.stopping else 1, s.deadline(), sid, s))
                        elif s.can_analyse():
                            work.append((2, s.deadline(), sid, s))
                    if not work:
                        self._cond.wait(timeout=0.02)
                if self._closed:
                    return
                rank, _, sid, session = min(work, key=lambda r: (r[0], r[1]))
            if rank == 2:
                session.analyse()
                continue
            slack = session.deadline() - time.monotonic()
            if slack < DRAW_MARGIN_S:
                with self._cond:
                    self._hold_hearing_until = time.monotonic() + HOLD_HEARING_S
            t0 = time.perf_counter()
            # Too late to make it at full quality: fewer steps, so the frames still come and the next draws catch up.
            drawn = session.draw(hurry=slack < self._draw_s and not session.stopping, lead_s=lead)
            self._draw_s = 0.8 * self._draw_s + 0.2 * (time.perf_counter() - t0)
            if drawn is not None and self._heard(sid):
                self.emit(sid, "frames", {"start": drawn.start, "frames": drawn.frames()})
            self._maybe_save(sid, session)

    def _hear_loop(self) -> None:
        while True:
            with self._cond:
                waiting: list[tuple[bool, float, str, LiveSession]] = []
                while not self._closed and not waiting:
                    held = time.monotonic() < self._hold_hearing_until
                    waiting = [(not s.stopping, s.last_heard, sid, s) for sid, s in self._sessions.items()
                               if s.wants_hearing() and (s.stopping or not held)]
                    if not waiting:
                        self._cond.wait(timeout=0.1)
                if self._closed:
                    return
                _, _, sid, session = min(waiting, key=lambda r: (r[0], r[1]))
            try:
                words, placed = session.hear()
            except Exception:  # one session's bad pass must not end the others'
                log.exception("live recognition failed for session %s", sid)
                with session.lock:
                    session.heard_to = session.audio.total
                words, placed = [], []
            if self._heard(sid):
                if words:
                    self.emit(sid, "words", {"words": word_docs(words)})
                if placed:
                    self.emit(sid, "segments", {"segments": segment_docs(placed)})
            self._maybe_save(sid, session)

    def _maybe_save(self, sid: str, session: LiveSession) -> None:
        """Once a stopped session is drawn and heard to its end, hand it to the saving thread (once)."""
        if not (session.done_drawing() and session.done_hearing()):
            return
        with self._cond:
            if self._sessions.get(sid) is not session:
                return
            del self._sessions[sid]
            self._saving.append((sid, session))
            self._cond.notify_all()

    def _save_loop(self) -> None:
        while True:
            with self._cond:
                while not self._saving and not self._closed:
                    self._cond.wait(timeout=0.5)
                if not self._saving:
                    return
                sid, session = self._saving[0]
            try:
                fields = self.save(session)
            except Exception:
                log.exception("live take of session %s not saved", sid)
                fields = {"saved": False, "error": "the take could not be saved (see the server log)"}
            with self._cond:
                self._saving.pop(0)
                self._listening.pop(sid, None)
            self.emit(sid, "end", fields)


def word_docs(words: list[Word]) -> list[dict[str, Any]]:
    return [{"word": w.text, "start": round(w.start, 3), "end": round(w.end, 3)} for w in words]


def segment_docs(placements: list[Placement]) -> list[dict[str, Any]]:
    return [{"unit": p.unit, "type": p.type, "start": round(p.start, 3), "end": round(p.end, 3), "score": round(p.score, 4),
             "word": p.word_text} for p in placements]


def message_text(kind: str, body: dict[str, Any]) -> str:
    """A message as the page reads it (``docs/LIVE.md``)."""
    return json.dumps({"type": kind, **body}, separators=(",", ":"))


__all__ = ["Drawn", "LiveConfig", "LiveEngine", "LiveRequest", "LiveSession", "Ring", "TakeSink", "message_text",
           "segment_docs", "word_docs"]
