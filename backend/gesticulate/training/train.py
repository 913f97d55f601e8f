"""The generator's train loop: x0-predicting DDPM with the Huber loss, one process or DDP under torchrun.

``torchrun --nproc-per-node 2 -m gesticulate train generator ...`` runs it data-parallel (gloo on
CPU, nccl on GPUs); each process draws its own windows, gradients are averaged by DDP.

A run saves its whole state (weights, EMA, optimiser, step, time spent, random states) to
``resume.pt`` in the checkpoint folder every few minutes, and a run started again with the same
checkpoint folder and configs continues from it: on this shared CPU a stopped session loses at
most those minutes, and the budget (``--minutes``) counts the time of every part.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.representation import MotionBasis, Normalizer
from gesticulate.diffusion.scheduler import DDIMScheduler
from gesticulate.paths import BUILD_DIR, MODELS_DIR, REPO_ROOT
from gesticulate.training.data import Clip, load_bandai_clips, load_beat2_folder, load_beat_folder, mirrored, split_clip
from gesticulate.training.pairing import PairedSpeech

if TYPE_CHECKING:
    import torch

    from gesticulate.diffusion.model import Denoiser
    from gesticulate.training.windows import Batch

DEFAULT_OUT = MODELS_DIR / "generator"
DEFAULT_CHECKPOINT_DIR = BUILD_DIR / "generator"


@dataclass
class TrainConfig:
    data_root: str = ""  # ../shared/data layout: Bandai takes + the BEAT2 take (its first 80 %)
    extra: list[str] = field(default_factory=list)  # "beat:PATH" or "beat2:PATH", whole folders to train on
    minutes: float = 20.0
    max_steps: int = 0  # 0: until the time is up
    batch: int = 16  # per process
    lr: float = 5e-4
    warmup: int = 100
    ema: float = 0.999
    p_speech: float = 0.5
    # Share of the styled windows given speech, the motion time-warped to it (training/pairing.py);
    # off by default: with it the speech drives the motion more, but a style prompt with speech
    # raises both arms, as the styled takes (mostly raising and waving) do (models/generator/README.md).
    p_paired: float = 0.0
    paired_utterances: int = 120  # espeak-ng utterances made for it
    paired_recorded_share: float = 0.5  # of those windows, the share with the recorded speech of the takes trained on
    speech_normal: float = 0.5  # share of the speech takes' windows shown with the style "normal"
    paired_contents: tuple[str, ...] = ()  # the Bandai contents that may be paired with speech; empty: all
    seed: int = 0
    threads: int = 0  # torch threads per process; 0 = torch's default
    out_dir: str = str(DEFAULT_OUT)
    checkpoint_dir: str = str(DEFAULT_CHECKPOINT_DIR)
    log_every: int = 50
    checkpoint_minutes: float = 5.0  # how often resume.pt is written (0: never)


RESUME_FILE = "resume.pt"


@dataclass
class TrainResult:
    steps: int
    seconds: float
    world_size: int
    final_loss: float  # mean Huber loss of the last log interval
    loss_curve: list[tuple[int, float]]
    train_frames: int
    speech_frames: int


def collect_clips(tc: TrainConfig) -> tuple[list[Clip], list[Clip]]:
    """(styled clips, speech clips) for training, the held-out parts excluded."""
    from gesticulate.text.encoder import default_encoder

    encoder = default_encoder()
    styled: list[Clip] = []
    speech: list[Clip] = []
    if tc.data_root:
        root = Path(tc.data_root)
        styled += load_bandai_clips(root, "train", mirrored=True)
        if (root / "beat2").is_dir():
            for clip in load_beat2_folder(root / "beat2", encoder):
                train, _ = split_clip(clip)
                speech += [train, mirrored(train)]
    for spec in tc.extra:
        kind, _, path = spec.partition(":")
        if kind == "beat":
            found = load_beat_folder(Path(path), encoder)
        elif kind == "beat2":
            found = load_beat2_folder(Path(path), encoder)
        else:
            raise ValueError(f"--data {spec!r}: expected beat:PATH or beat2:PATH")
        if not found:
            raise ValueError(f"--data {spec!r}: no takes with speech found there")
        speech += [c for clip in found for c in (clip, mirrored(clip))]
    return styled, speech


def style_embedding_table() -> dict[str, np.ndarray]:
    from gesticulate.style.prompts import style_prompt_table
    from gesticulate.text.encoder import default_encoder

    _, emb, rows = style_prompt_table(default_encoder())
    return {label: emb[idx] for label, idx in rows.items()}


def fit_representation(cfg: GeneratorConfig, styled: list[Clip], speech: list[Clip]) -> tuple[Normalizer, MotionBasis | None]:
    """The normaliser of all training motion and, if configured, the principal axes the denoiser works on."""
    all_motion = np.concatenate([c.motion for c in styled + speech]).astype(np.float64)
    normalizer = Normalizer.fit(all_motion)
    if not cfg.basis_dims:
        return normalizer, None
    n_styled = sum(c.frames for c in styled)
    weights = None
    if cfg.basis_speech_share > 0 and speech and styled:
        share = cfg.basis_speech_share
        weights = np.concatenate([np.full(n_styled, (1 - share) / n_styled),
                                  np.full(len(all_motion) - n_styled, share / (len(all_motion) - n_styled))])
    return normalizer, MotionBasis.fit(normalizer.encode(all_motion), normalizer, cfg.basis_dims, cfg.basis_whiten, weights)


def paired_speech(tc: TrainConfig, styled: list[Clip], speech: list[Clip]) -> list[PairedSpeech]:
    """Speech for the speechless motion (``--p-paired``): espeak-ng utterances and the takes' own speech."""
    if tc.p_paired <= 0 or not styled:
        return []
    from gesticulate.library.speech import espeak_available
    from gesticulate.training.pairing import PairingConfig, library_sentences, recorded_pool, synthetic_pool

    if not espeak_available():
        raise FileNotFoundError("speech for the speechless motion needs espeak-ng (apt install espeak-ng, "
                                "or train with --p-paired 0)")
    pairing = PairingConfig(utterances=tc.paired_utterances, seed=tc.seed)
    return synthetic_pool(library_sentences(), pairing) + recorded_pool(speech, pairing)


def learning_rate(tc: TrainConfig, step: int, progress: float) -> float:
    """Linear warm-up, then a cosine decay to a tenth of ``tc.lr`` over the budget (``progress`` 0..1)."""
    return tc.lr * min(1.0, (step + 1) / tc.warmup) * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0))))


def denoising_loss(
    net: torch.nn.Module, batch: Batch, ab: torch.Tensor, cfg: GeneratorConfig, device: torch.device,
) -> torch.Tensor:
    """The x0-prediction loss of one batch of windows (Huber, plus a velocity term), noised at random steps."""
    import torch
    import torch.nn.functional as F

    from gesticulate.diffusion.model import preconditioning

    x0, audio, text, seed, style, keep = (
        torch.from_numpy(a).to(device) for a in (batch.x0, batch.audio, batch.text, batch.seed, batch.style, batch.keep)
    )
    t = torch.randint(0, cfg.train_steps, (len(x0),), device=device)
    noise = torch.randn_like(x0)
    a_t = ab[t][:, None, None]
    x_t = a_t.sqrt() * x0 + (1 - a_t).sqrt() * noise
    pred = net(x_t, t, audio, text, seed, style, keep)
    # With the skip, the x0 error is divided by c_out (Karras et al.'s weighting), so that the
    # small errors of the low-noise steps count as much as those of the noisy ones.
    scale = preconditioning(a_t, cfg.sigma_data)[1] if cfg.sigma_data > 0 else torch.ones_like(a_t)
    err = (pred - x0) / scale
    zero = torch.zeros_like(err)
    loss = F.huber_loss(err, zero, delta=cfg.huber_delta)
    if cfg.velocity_weight > 0:
        loss = loss + cfg.velocity_weight * F.huber_loss(err[:, 1:] - err[:, :-1], zero[:, 1:], delta=cfg.huber_delta)
    return loss


def train(cfg: GeneratorConfig, tc: TrainConfig) -> TrainResult:
    import torch
    import torch.distributed as dist

    from gesticulate.diffusion.model import Denoiser
    from gesticulate.training.windows import WindowSampler

    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    if tc.threads:
        torch.set_num_threads(tc.threads)
    if world > 1:
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    device = torch.device(f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}" if torch.cuda.is_available() else "cpu")
    torch.manual_seed(tc.seed)  # same initial weights on every rank
    rng = np.random.default_rng(tc.seed + 1000 * rank)

    styled, speech = collect_clips(tc)
    normalizer, basis = fit_representation(cfg, styled, speech)
    paired = paired_speech(tc, styled, speech)
    sampler = WindowSampler(styled, speech, cfg, normalizer, style_embedding_table(), tc.p_speech, basis, paired, tc.p_paired,
                            tc.paired_recorded_share, tc.speech_normal, frozenset(tc.paired_contents))
    sched = DDIMScheduler(cfg.train_steps, cfg.schedule)
    ab = torch.tensor(sched.alphas_cumprod, dtype=torch.float32, device=device)

    model = Denoiser(cfg).to(device)
    ema = Denoiser(cfg).to(device)
    ema.load_state_dict(model.state_dict())
    ema.requires_grad_(False)
    net = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    opt = torch.optim.AdamW(model.parameters(), lr=tc.lr, weight_decay=0.01)

    budget = tc.minutes * 60.0
    step, spent = 0, 0.0
    losses: list[float] = []
    curve: list[tuple[int, float]] = []
    resume_path = Path(tc.checkpoint_dir) / RESUME_FILE
    if resume_path.is_file():
        step, spent, losses, curve = load_resume(resume_path, cfg, tc, model, ema, opt, rng, rank)
        if rank == 0:
            print(f"resumed from {resume_path} at step {step}, {spent:.0f}s spent", flush=True)
    start = time.time() - spent
    last_save = time.time()
    while True:
        elapsed = time.time() - start
        if rank == 0 and tc.checkpoint_minutes > 0 and time.time() - last_save >= tc.checkpoint_minutes * 60.0:
            save_resume(resume_path, cfg, tc, model, ema, opt, rng, step, elapsed, losses, curve)
            last_save = time.time()
        done = (tc.max_steps and step >= tc.max_steps) or (not tc.max_steps and elapsed >= budget)
        flag = torch.tensor([1.0 if done else 0.0], device=device)
        if world > 1:
            dist.all_reduce(flag)  # rank 0's clock may differ: stop together when any rank is done
        if flag.item() > 0:
            break
        lr = learning_rate(tc, step, step / tc.max_steps if tc.max_steps else elapsed / budget)
        for group in opt.param_groups:
            group["lr"] = lr
        loss = denoising_loss(net, sampler.sample(tc.batch, rng), ab, cfg, device)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        decay = min(tc.ema, (1 + step) / (10 + step))
        with torch.no_grad():
            for pe, pm in zip(ema.parameters(), model.parameters(), strict=True):
                pe.mul_(decay).add_(pm.detach(), alpha=1 - decay)
        losses.append(float(loss.item()))
        step += 1
        if step % tc.log_every == 0:
            mean = float(np.mean(losses[-tc.log_every :]))
            curve.append((step, mean))
            if rank == 0:
                print(f"step {step} loss {mean:.4f} lr {lr:.2e} {time.time() - start:.0f}s", flush=True)

    seconds = time.time() - start
    tail = losses[-tc.log_every :] or [float("nan")]
    result = TrainResult(step, seconds, world, float(np.mean(tail)), curve,
                         int(sum(c.frames for c in styled + speech)), int(sum(c.frames for c in speech)))
    if rank == 0:
        save(ema, cfg, tc, normalizer, basis, result)
        save_resume(resume_path, cfg, tc, model, ema, opt, rng, step, seconds, losses, curve)
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return result


def _resume_key(cfg: GeneratorConfig, tc: TrainConfig) -> dict:
    """What must match for a saved state to be continued: the model and the run, not its length or folders."""
    run = {k: v for k, v in asdict(tc).items() if k not in ("minutes", "max_steps", "threads", "out_dir", "checkpoint_dir",
                                                            "log_every", "checkpoint_minutes")}
    return {"model": asdict(cfg), "run": run}


def save_resume(
    path: Path, cfg: GeneratorConfig, tc: TrainConfig, model: Denoiser, ema: Denoiser, opt: torch.optim.Optimizer,
    rng: np.random.Generator, step: int, spent: float, losses: list[float], curve: list[tuple[int, float]],
) -> None:
    """The whole training state, written to a temporary file first so that a kill mid-write keeps the last one."""
    import torch

    path.parent.mkdir(parents=True, exist_ok=True)
    state = {"key": _resume_key(cfg, tc), "model": model.state_dict(), "ema": ema.state_dict(), "opt": opt.state_dict(),
             "step": step, "spent": spent, "losses": losses[-tc.log_every :], "curve": curve,
             "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state()}
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    tmp.replace(path)


def load_resume(
    path: Path, cfg: GeneratorConfig, tc: TrainConfig, model: Denoiser, ema: Denoiser, opt: torch.optim.Optimizer,
    rng: np.random.Generator, rank: int,
) -> tuple[int, float, list[float], list[tuple[int, float]]]:
    """Loads a state saved by ``save_resume`` into the given objects; (step, seconds spent, recent losses, curve)."""
    import torch

    state = torch.load(path, weights_only=False)
    if state["key"] != _resume_key(cfg, tc):
        raise ValueError(f"{path} was saved by a run with other settings; use another --checkpoint-dir or delete it")
    model.load_state_dict(state["model"])
    ema.load_state_dict(state["ema"])
    opt.load_state_dict(state["opt"])
    if rank == 0:  # other ranks keep their own streams of windows
        rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
    return int(state["step"]), float(state["spent"]), list(state["losses"]), [(int(s), float(v)) for s, v in state["curve"]]


def _relative(path: str) -> str:
    return os.path.relpath(Path(path).resolve(), REPO_ROOT) if path else path


def repo_relative(tc: TrainConfig) -> dict:
    """The training config with its paths relative to the repository, so that train.json says nothing of this machine."""
    doc = asdict(tc)
    for key in ("data_root", "out_dir", "checkpoint_dir"):
        doc[key] = _relative(doc[key])
    doc["extra"] = [f"{kind}:{_relative(path)}" for kind, _, path in (spec.partition(":") for spec in tc.extra)]
    return doc


def save(
    model: Denoiser, cfg: GeneratorConfig, tc: TrainConfig, normalizer: Normalizer, basis: MotionBasis | None, result: TrainResult
) -> None:
    """Checkpoint + config in the checkpoint folder; ONNX + config + normaliser (+ basis) in the model folder."""
    import torch

    from gesticulate.diffusion.export import export_denoiser

    ckpt_dir, out_dir = Path(tc.checkpoint_dir), Path(tc.out_dir)
    ckpt_dir.mkdir(parents=True, exist_ok=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.save(model.state_dict(), ckpt_dir / "denoiser.pt")
    for folder in (ckpt_dir, out_dir):
        cfg.save(folder / "config.json")
        normalizer.save(folder / "normalizer.npz")
        if basis is not None:
            basis.save(folder / "basis.npz")
        else:
            (folder / "basis.npz").unlink(missing_ok=True)  # a basis left by an earlier run would be read with this model
        (folder / "train.json").write_text(json.dumps({"train": repo_relative(tc), "result": asdict(result)}, indent=2) + "\n")
    export_denoiser(model, cfg, out_dir / "denoiser.onnx")
