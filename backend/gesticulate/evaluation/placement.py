"""Are retrieved gestures placed where their meaning is spoken? (issue: "units really appear")

Novel sentences, none of them among the library's example sentences, each with a semantic
word and the unit types that would show it, spoken by an espeak-ng voice the retrieval
model never heard. A sentence is a hit when the pipeline places a unit of one of those
types with its one-third point within ``TOLERANCE_S`` of the word.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from typing import Any, TypedDict

from gesticulate.audio.decode import decode_audio
from gesticulate.library.texts import load_texts
from gesticulate.pipeline import SynthesisRequest, Synthesizer
from gesticulate.transcript.words import Word, normalize_word

VOICE = "en-gb-scotland+m2"  # not among the library's voices (library/speech.py)
TOLERANCE_S = 1.0


@dataclass(frozen=True)
class Probe:
    sentence: str
    word: str  # the semantic word, as spoken
    types: tuple[str, ...]  # unit types that show it (the sources' names too: read by meaning, ``types_by_meaning``)


PROBES = (
    Probe("Let me count: one, two, three.", "three", ("FINGERS_THREE", "FINGERS_ONE", "FINGERS_TWO")),
    Probe("I only have two small requests today.", "two", ("FINGERS_TWO", "VICTORY")),
    Probe("Hello, it is great to meet all of you.", "hello", ("HELLO", "WAVE_RIGHT_HAND", "WAVE_LEFT_HAND",
                                                                "WAVE_BOTH_HANDS", "WAVE_HAPPILY")),
    Probe("No, I really do not agree with that.", "no", ("SHAKE_HEAD", "DONT_LIKE", "STOP", "BAD", "THUMBS_DOWN")),
    Probe("That was a great result, well done team.", "great", ("THUMBS_UP", "GOOD", "OK_SIGN", "HAPPY")),
    Probe("Goodbye my friends, until next time.", "goodbye", ("GOODBYE", "BYE", "BYE_BYE", "WAVE_RIGHT_HAND",
                                                               "WAVE_LEFT_HAND", "WAVE_BOTH_HANDS")),
    Probe("Please stop talking for a moment.", "stop", ("STOP", "POINT_UP", "QUIT")),
    Probe("The new building is absolutely huge.", "huge", ("BIG", "MANY")),
    Probe("Give me just a tiny piece of cake.", "tiny", ("A_LITTLE_BIT", "SMALL")),
    Probe("I was thinking about your plan last night.", "thinking", ("THINK", "THEME_HEAD_DOWN")),
    Probe("Come over here and sit with us.", "come", ("COME", "CALL")),
    Probe("We finally won the championship.", "won", ("VICTORY", "FIST", "RAISE_BOTH_HANDS")),
    Probe("I am so very sorry about the delay.", "sorry", ("SORRY", "BOW")),
    Probe("You should be the one who decides.", "you", ("DEICTIC_YOU", "POINT_LISTENER")),
    Probe("Just relax and take a deep breath.", "relax", ("RELAX", "CALM_DOWN")),
    Probe("Look at the mountains over there.", "there", ("DEICTIC_THERE", "DEICTIC_THAT", "GUIDE", "LOOK_AT")),
)


class PlacedUnit(TypedDict):
    type: str
    unit: str
    anchor: float  # seconds: the unit's one-third point
    word: str
    score: float


class Row(TypedDict):
    sentence: str
    word: str
    word_time: float | None
    hit: bool
    placed: list[PlacedUnit]


def speak(text: str, voice: str = VOICE) -> bytes:
    return subprocess.run(["espeak-ng", "--stdout", "-v", voice, "-s", "160", text], capture_output=True, check=True).stdout


def _word_time(words: list[Word], word: str) -> float | None:
    for w in words:
        if normalize_word(w.text) == word:
            return (w.start + w.end) / 2
    return None


def types_by_meaning(names: tuple[str, ...]) -> frozenset[str]:
    """The library's types (by meaning) that the probes' source type names belong to (unknown names dropped)."""
    texts = load_texts()
    out = set()
    for name in names:
        try:
            out.add(texts.meaning_of(name))
        except KeyError:
            continue
    return frozenset(out)


def evaluate_placement(synthesizer: Synthesizer, recognise: bool = False) -> dict[str, Any]:
    rows: list[Row] = []
    wanted = [types_by_meaning(probe.types) for probe in PROBES]
    for probe, types in zip(PROBES, wanted, strict=True):
        audio = decode_audio(speak(probe.sentence))
        transcript = None if recognise else probe.sentence
        result = synthesizer.synthesize(audio, SynthesisRequest(transcript=transcript))
        # Where the word is: from the aligned words, or, when recognised, where the true text aligns.
        truth = result.words if not recognise else synthesizer.transcribe(audio, probe.sentence).words
        at = _word_time(truth, probe.word)
        placed: list[PlacedUnit] = [
            {"type": p.type, "unit": p.unit, "anchor": round(p.start + (p.end - p.start) / 3, 2), "word": p.word_text,
             "score": round(p.score, 3)} for p in result.placements]
        hit = at is not None and any(p["type"] in types and abs(p["anchor"] - at) <= TOLERANCE_S for p in placed)
        rows.append({"sentence": probe.sentence, "word": probe.word, "word_time": at, "hit": hit, "placed": placed})
    hits = sum(r["hit"] for r in rows)
    placed_total = sum(len(r["placed"]) for r in rows)
    relevant = sum(p["type"] in types for types, r in zip(wanted, rows, strict=True) for p in r["placed"])
    return {
        "voice": VOICE, "transcript": "recognised" if recognise else "given", "tolerance_s": TOLERANCE_S,
        "sentences": len(rows), "hits": hits, "rate": round(hits / len(rows), 3),
        "placements": placed_total, "placements_of_a_right_type": relevant, "rows": rows,
    }


def format_placement(report: dict[str, Any]) -> str:
    lines = [f"placement of semantic gestures ({report['transcript']} transcript, voice {report['voice']}): "
             f"{report['hits']}/{report['sentences']} sentences = {report['rate']:.0%}; "
             f"{report['placements_of_a_right_type']}/{report['placements']} placements of a right type"]
    for r in report["rows"]:
        got = ", ".join(f"{p['type']}@{p['anchor']:.1f}s" for p in r["placed"]) or "-"
        when = "?" if r["word_time"] is None else f"{r['word_time']:.1f}s"
        lines.append(f"  {'HIT ' if r['hit'] else '    '} {r['sentence']:<45} {r['word']!r}@{when}: {got}")
    return "\n".join(lines)
