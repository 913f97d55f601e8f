"""Speech recognition and alignment, Whisper against pocketsphinx in the same run.

Usage:
  python benchmarks/bench_asr.py [--only beat2 espeak] [--voices V ...] [--sentences N] [--asr-model DIR] [--json out.json]

Part "beat2": the BEAT2 take (64 s of conversational English) against its TextGrid (199 words):
  whisper            Whisper base (int8, Silero VAD) greedy, with beams of 3 and 5 (the default marked),
                     and the default with its encoder reading every window's whole 30 s (the baseline of
                     the shorter encoder pass: Whisper as trained, padding and all)
  whisper + align    Whisper's words, timed by forced alignment (pocketsphinx) instead of Whisper
  pocketsphinx       the old recogniser (VAD chunks, its default worker processes)
  align, true text   forced alignment of the TextGrid's own text: the transcript-given path
  whisper, true text Whisper's times carried to the true text (the matched words): the other
                     candidate for the transcript-given path
Part "espeak": benchmarks/data/asr_sentences.txt (110 sentences written for this) spoken by
espeak-ng in voices the gesture library does not use, 10 sentences a take with 0.6 s pauses; and
part "one by one": the same sentences, each its own take (2-5 s: the short windows of a streamed
take's first chunk and of live mode), the default against its whole-window baseline.

WER: lower case, punctuation stripped, Levenshtein; start error: |start difference| of the words
the WER alignment matches. Wall and CPU time (this process and its children), RTF = wall /
audio; "60 s in" scales the wall time to a minute of audio. Peak RSS: this process's maximum
after the Whisper rows (the model loaded and run), pocketsphinx's workers apart. The load
average before and after each part is printed: the machine may be shared.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, decode_audio
from gesticulate.paths import beat2_take, default_data_root
from gesticulate.transcript.align import align
from gesticulate.transcript.evaluate import score_words
from gesticulate.transcript.recognize import PocketsphinxRecognizer, RecognizerConfig
from gesticulate.transcript.textgrid import read_textgrid
from gesticulate.transcript.whisper import WhisperRecognizer
from gesticulate.transcript.words import Word, normalize_text

SENTENCES = Path(__file__).parent / "data" / "asr_sentences.txt"
# Not among the library's voices (library/speech.py); the first is the voice of `gesticulate eval synthesis`.
VOICES = ("en-gb-scotland+m2", "en-us+m2")
BEAMS = (1, 3, 5)  # greedy and two beams, from the one loaded model
DEFAULT_MARK = " (default)"
PER_TAKE, PAUSE_S, SPEED = 10, 0.6, 160


@dataclass
class Row:
    part: str
    system: str
    audio_s: float
    wall_s: float
    cpu_s: float
    reference_words: int
    errors: tuple[int, int, int]  # substitutions, deletions, insertions
    matched: int
    start_error_ms: tuple[float, float] | None  # mean, median
    given_text: bool = False

    @property
    def wer(self) -> float:
        return sum(self.errors) / max(1, self.reference_words)

    def as_dict(self) -> dict[str, Any]:
        return {"part": self.part, "system": self.system, "audio_s": round(self.audio_s, 1), "wall_s": round(self.wall_s, 2),
                "cpu_s": round(self.cpu_s, 2), "rtf": round(self.wall_s / self.audio_s, 3),
                "wer": None if self.given_text else round(self.wer, 3), "sdi": list(self.errors), "matched": self.matched,
                "start_error_ms": self.start_error_ms}


def cpu_seconds() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def timed(run: Callable[[], list[Word]]) -> tuple[list[Word], float, float]:
    wall, cpu = time.perf_counter(), cpu_seconds()
    words = run()
    return words, time.perf_counter() - wall, cpu_seconds() - cpu


def scored(part: str, system: str, reference: list[Word], words: list[Word], wall: float, cpu: float, audio_s: float,
           given_text: bool = False) -> Row:
    s = score_words(reference, words)
    e = s.start_errors() * 1000
    timing = (round(float(e.mean()), 0), round(float(np.median(e)), 0)) if len(e) else None
    return Row(part, system, audio_s, wall, cpu, s.reference_words, (s.substitutions, s.deletions, s.insertions),
               len(s.matched), timing, given_text)


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def beat2(whisper: WhisperRecognizer, whole: WhisperRecognizer, data_root: Path) -> tuple[list[Row], float]:
    """The rows, and the peak RSS (MB) with Whisper loaded and run, before any pocketsphinx row."""
    audio = decode_audio(beat2_take(data_root, ".wav"))
    reference = read_textgrid(beat2_take(data_root, ".TextGrid"))
    x, rate, dur = audio.samples, audio.sample_rate, audio.duration
    rows = []
    heard: list[Word] = []
    for name, recognizer in whisper_systems(whisper, whole):
        words, wall, cpu = timed(lambda recognizer=recognizer: recognizer.recognize(x, rate))
        rows.append(scored("beat2", name, reference, words, wall, cpu, dur))
        heard = words if recognizer is not whole and recognizer.config == whisper.config else heard
    peak = peak_rss_mb()
    text = " ".join(w.text for w in heard)
    words, wall2, cpu2 = timed(lambda: align(x, rate, text))
    default = next(r for r in rows if r.system.endswith(DEFAULT_MARK))
    rows.append(scored("beat2", f"{whisper.model_dir.name} default + align() for the times", reference, words,
                       default.wall_s + wall2, default.cpu_s + cpu2, dur))
    sphinx = PocketsphinxRecognizer(RecognizerConfig())
    words, wall, cpu = timed(lambda: sphinx.recognize(x, rate))
    rows.append(scored("beat2", f"pocketsphinx, {RecognizerConfig().worker_count()} worker processes", reference, words,
                       wall, cpu, dur))
    true_text = " ".join(w.text for w in reference)
    words, wall, cpu = timed(lambda: align(x, rate, true_text))
    rows.append(scored("beat2", "transcript given: align() (pocketsphinx)", reference, words, wall, cpu, dur, given_text=True))
    # Whisper's own times on the given text: the words it matched keep its times (score_words's matches).
    rows.append(scored("beat2", "transcript given: Whisper's times (matched words)", reference, heard, default.wall_s,
                       default.cpu_s, dur, given_text=True))
    return rows, peak


def whisper_systems(whisper: WhisperRecognizer, whole: WhisperRecognizer) -> list[tuple[str, WhisperRecognizer]]:
    """Greedy and beams of 3 and 5 from the one loaded model, the configured default's name ending in DEFAULT_MARK;
    then the default reading whole windows."""
    out = []
    for beam in BEAMS:
        name = f"{whisper.model_dir.name}, " + ("greedy" if beam == 1 else f"beam {beam}")
        out.append((name + (DEFAULT_MARK if beam == whisper.config.beam_size else ""), whisper.configured(beam_size=beam)))
    uncut = (f"{whisper.model_dir.name} default, Whisper's own word times (not cut to the speech)",
             whisper.configured(trim_words_to_speech=False))
    return [*out, uncut, whole_window_system(whisper, whole)]


def whole_window_system(whisper: WhisperRecognizer, whole: WhisperRecognizer) -> tuple[str, WhisperRecognizer]:
    beam = "greedy" if whole.config.beam_size == 1 else f"beam {whole.config.beam_size}"
    return f"{whisper.model_dir.name}, {beam}, encoder on the whole 30 s window", whole


def say(text: str, voice: str) -> np.ndarray:
    wav = subprocess.run(["espeak-ng", "--stdout", "-v", voice, "-s", str(SPEED), text], capture_output=True, check=True).stdout
    return decode_audio(wav).samples


def espeak_takes(sentences: list[str], voice: str) -> list[tuple[np.ndarray, list[Word]]]:
    takes = []
    for i in range(0, len(sentences), PER_TAKE):
        group = sentences[i : i + PER_TAKE]
        pause = np.zeros(round(PAUSE_S * DEFAULT_SAMPLE_RATE), np.float32)
        x = np.concatenate([part for s in group for part in (say(s, voice), pause)])
        takes.append((x, [Word(t, 0.0, 0.0) for s in group for t in normalize_text(s)]))
    return takes


def espeak(whisper: WhisperRecognizer, whole: WhisperRecognizer, sentences: list[str], voice: str) -> list[Row]:
    takes = espeak_takes(sentences, voice)
    systems: list[tuple[str, Callable[[np.ndarray], list[Word]]]] = [
        (name, lambda x, r=recognizer: r.recognize(x, DEFAULT_SAMPLE_RATE))
        for name, recognizer in whisper_systems(whisper, whole)
    ]
    systems.append(("pocketsphinx", lambda x: PocketsphinxRecognizer().recognize(x, DEFAULT_SAMPLE_RATE)))
    return scored_takes(f"espeak {voice}", takes, systems)


def one_by_one(whisper: WhisperRecognizer, whole: WhisperRecognizer, sentences: list[str], voice: str) -> list[Row]:
    takes = [(say(s, voice), [Word(t, 0.0, 0.0) for t in normalize_text(s)]) for s in sentences]
    systems: list[tuple[str, Callable[[np.ndarray], list[Word]]]] = [
        (name, lambda x, r=recognizer: r.recognize(x, DEFAULT_SAMPLE_RATE))
        for name, recognizer in ((f"{whisper.model_dir.name}, beam {whisper.config.beam_size}{DEFAULT_MARK}", whisper),
                                 whole_window_system(whisper, whole))
    ]
    return scored_takes(f"one by one {voice}", takes, systems)


def scored_takes(part: str, takes: list[tuple[np.ndarray, list[Word]]],
                 systems: list[tuple[str, Callable[[np.ndarray], list[Word]]]]) -> list[Row]:
    audio_s = sum(len(x) for x, _ in takes) / DEFAULT_SAMPLE_RATE
    reference = [w for _, ref in takes for w in ref]
    rows = []
    for name, run in systems:
        # Takes are scored one after another as one long reference: no take's words can match another's.
        heard: list[Word] = []
        wall = cpu = 0.0
        for x, _ in takes:
            words, w, c = timed(lambda x=x, run=run: run(x))
            heard += words
            wall, cpu = wall + w, cpu + c
        row = scored(part, name, reference, heard, wall, cpu, audio_s)
        row.start_error_ms = None  # the sentences' word times are not known
        rows.append(row)
    return rows


def table(rows: list[Row]) -> str:
    lines = ["| part | system | WER | S / D / I | matched | start error mean / median (ms) | wall (s) | CPU (s) | RTF "
             "| 60 s in (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        wer = "(text given)" if r.given_text else f"{r.wer:.3f}"
        timing = f"{r.start_error_ms[0]:.0f} / {r.start_error_ms[1]:.0f}" if r.start_error_ms else "-"
        sdi = " / ".join(str(n) for n in r.errors)
        lines.append(f"| {r.part} | {r.system} | {wer} | {sdi} | {r.matched} | {timing} | {r.wall_s:.1f} | {r.cpu_s:.1f} | "
                     f"{r.wall_s / r.audio_s:.3f} | {60 * r.wall_s / r.audio_s:.1f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data-root", type=Path, default=default_data_root())
    parts = ("beat2", "espeak", "one-by-one")
    parser.add_argument("--only", nargs="*", choices=parts, default=parts)
    parser.add_argument("--voices", nargs="*", default=list(VOICES))
    parser.add_argument("--sentences", type=int, default=0, help="the first N sentences only (0: all)")
    parser.add_argument("--threads", type=int, default=1, help="Whisper's CPU threads (the runtime uses one)")
    parser.add_argument("--asr-model", type=Path, help="another faster-whisper folder for the Whisper rows")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")
    t0 = time.perf_counter()
    from gesticulate.transcript.whisper import WINDOW_FRAMES, WhisperConfig

    whisper = WhisperRecognizer(WhisperConfig(model_dir=args.asr_model, threads=args.threads))
    whole = WhisperRecognizer(replace(whisper.config, encoder_min_frames=WINDOW_FRAMES))
    load_s = time.perf_counter() - t0
    report: dict[str, Any] = {"whisper_load_s": round(load_s, 2), "rows": []}
    rows: list[Row] = []
    if "beat2" in args.only:
        beat2_rows, peak = beat2(whisper, whole, args.data_root)
        rows += beat2_rows
        report["peak_rss_mb_after_whisper"] = round(peak, 1)
        print(f"beat2 done; load average {os.getloadavg()[0]:.1f}")
    sentences = [s for s in SENTENCES.read_text().splitlines() if s.strip() and not s.startswith("#")]
    sentences = sentences[: args.sentences] if args.sentences else sentences
    for part, run in (("espeak", espeak), ("one-by-one", one_by_one)):
        if part in args.only:
            for voice in args.voices:
                rows += run(whisper, whole, sentences, voice)
                print(f"{part} {voice} ({len(sentences)} sentences) done; load average {os.getloadavg()[0]:.1f}")
    print(f"\nWhisper base loaded in {load_s:.2f} s (import included); peak RSS "
          f"{report.get('peak_rss_mb_after_whisper', float('nan')):.0f} MB after the BEAT2 Whisper rows (greedy, beam)\n")
    print(table(rows))
    print(f"\nload average after {os.getloadavg()[0]:.1f}")
    if args.json:
        report["rows"] = [r.as_dict() for r in rows]
        report["load_after"] = round(os.getloadavg()[0], 2)
        args.json.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
