"""``gesticulate synth``: files in, BVH and JSON out, user errors as messages."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from gesticulate.audio.decode import decode_audio
from gesticulate.cli import main
from gesticulate.formats.bvh import read_bvh, write_bvh
from gesticulate.motion.motion import Motion
from gesticulate.pipeline import SynthesisRequest, Synthesizer


def _speech(tmp_path: Path, text: str = "Hello there. Let me count: one, two, three.") -> Path:
    path = tmp_path / "speech.wav"
    subprocess.run(["espeak-ng", "-w", str(path), "-v", "en-us", text], check=True)
    return path


def test_synth_writes_bvh_and_json_as_long_as_the_speech(tmp_path: Path, capsys) -> None:
    wav = _speech(tmp_path)
    out, doc_path = tmp_path / "out.bvh", tmp_path / "out.json"
    code = main(["synth", str(wav), "--style", "excited", "--seed", "1", "-o", str(out), "--json", str(doc_path)])
    assert code == 0
    frames = math.ceil(decode_audio(wav).duration * 30 - 1e-6)
    assert read_bvh(out).num_frames == frames
    doc = json.loads(doc_path.read_text())
    assert len(doc["frames"]) == frames and doc["fps"] == 30 and doc["words"] and isinstance(doc["gamma"], float)
    assert "retrieved gestures" in capsys.readouterr().out


def test_synth_user_errors_are_messages_not_tracebacks(tmp_path: Path) -> None:
    junk = tmp_path / "junk.wav"
    junk.write_bytes(b"RIFF....not really a wave file" * 10)
    run = subprocess.run([sys.executable, "-m", "gesticulate", "synth", str(junk), "-o", str(tmp_path / "o.bvh")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.startswith("gesticulate: ") and "Traceback" not in run.stderr
    wav = _speech(tmp_path, "Hello.")
    run = subprocess.run([sys.executable, "-m", "gesticulate", "synth", str(wav), "--gamma", "7", "-o", str(tmp_path / "o.bvh")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "gamma" in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "o.bvh").exists()
    run = subprocess.run([sys.executable, "-m", "gesticulate", "synth", str(wav), "--asr-model", str(tmp_path / "nowhere"),
                          "-o", str(tmp_path / "o.bvh")], capture_output=True, text=True)
    assert run.returncode == 2 and "no Whisper model folder" in run.stderr and "--asr pocketsphinx" in run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / "o.bvh").exists()


def test_seed_pose_is_where_the_motion_starts(tmp_path: Path, synthesizer: Synthesizer) -> None:
    # A held mid-gesture pose of a two-handed unit: far from any neutral stance.
    unit = next(u for u in synthesizer.library.units if u.type == "HOORAY")
    motion = synthesizer.library.motion(unit.id)
    mid = motion.num_frames // 2
    held = Motion(motion.skeleton, motion.fps, np.repeat(motion.root_positions[mid : mid + 1], 15, axis=0),
                  np.repeat(motion.rotations[mid : mid + 1], 15, axis=0))
    write_bvh(tmp_path / "seed.bvh", held)
    speech = decode_audio(_speech(tmp_path, "Well, hello."))
    from gesticulate.importers.detect import import_motion
    from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply

    seed = import_motion(tmp_path / "seed.bvh")
    # Words no library unit is about: no retrieved unit, generated motion only.
    result = synthesizer.synthesize(speech, SynthesisRequest(transcript="the of a", seed_pose=seed))
    neutral = synthesizer.synthesize(speech, SynthesisRequest(transcript="the of a"))

    def gap(q) -> float:
        return float(quat_angle(quat_multiply(quat_conjugate(q), seed.rotations[-1])).mean())

    # The first frame continues from the seed's last one, far closer than the neutral start; also when a
    # retrieved unit starts the take (it then fades in from the seed within a few frames).
    assert gap(result.motion.rotations[0]) < 0.5 * gap(neutral.motion.rotations[0])
    text = "Well, hello."
    with_unit = synthesizer.synthesize(speech, SynthesisRequest(transcript=text, seed_pose=seed))
    neutral_unit = synthesizer.synthesize(speech, SynthesisRequest(transcript=text))
    assert with_unit.placements and with_unit.placements[0].start == 0.0
    assert gap(with_unit.motion.rotations[0]) < 0.7 * gap(neutral_unit.motion.rotations[0])
