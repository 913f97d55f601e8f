import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.diffusion.sampler import Conditions, Generator  # noqa: E402
from gesticulate.training.train import TrainConfig, train  # noqa: E402
from tests.diffusion.small import small_config  # noqa: E402
from tests.training.speech_data import write_beat_folder  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def test_train_loop_saves_a_model_the_runtime_can_sample(tmp_path: Path) -> None:
    beat = write_beat_folder(tmp_path / "beat")
    tc = TrainConfig(data_root="", extra=[f"beat:{beat}"], max_steps=4, batch=2, out_dir=str(tmp_path / "model"),
                     checkpoint_dir=str(tmp_path / "ckpt"), log_every=2, threads=1)
    cfg = replace(small_config(), motion_dim=16, basis_dims=16)  # the shipped kind: the denoiser on principal axes
    result = train(cfg, tc)
    assert result.steps == 4 and result.world_size == 1 and np.isfinite(result.final_loss)
    assert [s for s, _ in result.loss_curve] == [2, 4]
    for name in ("config.json", "normalizer.npz", "basis.npz", "train.json", "denoiser.onnx"):
        assert (tmp_path / "model" / name).is_file()
    assert (tmp_path / "ckpt" / "denoiser.pt").is_file() and (tmp_path / "ckpt" / "config.json").is_file()
    # train.json names its paths relative to the repository, never this machine's absolute ones.
    recorded = json.loads((tmp_path / "model" / "train.json").read_text())["train"]
    assert not Path(recorded["out_dir"]).is_absolute() and not Path(recorded["extra"][0].partition(":")[2]).is_absolute()
    assert (REPO / recorded["out_dir"]).resolve() == (tmp_path / "model").resolve()
    gen = Generator.load(tmp_path / "model")
    motion = gen.decode_motion(gen.sample_features(Conditions(None, None, None, 0.5), 45, gen.seed_features(None), 3,
                                                   np.random.default_rng(0)))
    assert motion.num_frames == 45 and np.isfinite(motion.rotations).all()


def test_ddp_with_two_processes_on_cpu(tmp_path: Path) -> None:
    beat = write_beat_folder(tmp_path / "beat")
    cfg_path = tmp_path / "small.json"
    small_config().save(cfg_path)
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=f"{REPO / 'backend'}{os.pathsep}{REPO}")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2", "-m", "gesticulate",
           "train", "generator", "--no-default-data", "--data", f"beat:{beat}", "--steps", "3", "--batch", "2",
           "--threads", "1", "--config", str(cfg_path), "--out", str(tmp_path / "model"),
           "--checkpoint-dir", str(tmp_path / "ckpt")]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "on 2 process(es)" in done.stdout
    info = json.loads((tmp_path / "model" / "train.json").read_text())
    assert info["result"]["world_size"] == 2 and info["result"]["steps"] == 3


def test_a_stopped_run_resumes_where_it_stopped(tmp_path: Path) -> None:
    beat = write_beat_folder(tmp_path / "beat")
    cfg = replace(small_config(), motion_dim=16, basis_dims=16)
    tc = TrainConfig(data_root="", extra=[f"beat:{beat}"], max_steps=3, batch=2, out_dir=str(tmp_path / "model"),
                     checkpoint_dir=str(tmp_path / "ckpt"), log_every=1, threads=1)
    first = train(cfg, tc)
    assert first.steps == 3 and (tmp_path / "ckpt" / "resume.pt").is_file()
    resumed = train(cfg, replace(tc, max_steps=5))
    # The second part starts at step 3 with the first part's loss curve, not from scratch.
    assert resumed.steps == 5 and [s for s, _ in resumed.loss_curve] == [1, 2, 3, 4, 5]
    assert resumed.loss_curve[:3] == first.loss_curve
    assert resumed.seconds >= first.seconds
    with pytest.raises(ValueError, match="other settings"):
        train(replace(cfg, d_model=48), replace(tc, max_steps=6))
