"""Export the torch denoiser to ONNX (fp32) and a torch stand-in of the ONNX session (training/test time only)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gesticulate.diffusion.config import GeneratorConfig

if TYPE_CHECKING:
    from gesticulate.diffusion.model import Denoiser

INPUTS = ("x_t", "t", "audio", "text", "seed", "style", "keep")


def example_inputs(cfg: GeneratorConfig, batch: int = 2) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    w, s = cfg.window, cfg.seed_frames
    return {
        "x_t": rng.standard_normal((batch, w, cfg.motion_dim)).astype(np.float32),
        "t": np.full((batch,), cfg.train_steps // 2, dtype=np.int64),
        "audio": rng.standard_normal((batch, w, cfg.audio_dim)).astype(np.float32),
        "text": rng.standard_normal((batch, w, cfg.text_dim)).astype(np.float32),
        "seed": rng.standard_normal((batch, s, cfg.motion_dim)).astype(np.float32),
        "style": rng.standard_normal((batch, cfg.style_dim)).astype(np.float32),
        "keep": np.ones((batch, 4), dtype=np.float32),
    }


def export_denoiser(model: Denoiser, cfg: GeneratorConfig, path: Path) -> Path:
    """Fixed window length (the sampler tiles runs by windows), dynamic batch."""
    import torch

    model.eval()
    args = tuple(torch.from_numpy(v) for v in example_inputs(cfg).values())
    dynamic = {name: {0: "batch"} for name in (*INPUTS, "x0")}
    with torch.no_grad():
        torch.onnx.export(model, args, str(path), input_names=list(INPUTS), output_names=["x0"], dynamic_axes=dynamic,
                          opset_version=17, dynamo=False)
    return path


class TorchDenoise:
    """Calls the torch model with the ONNX session's numpy interface (for parity tests)."""

    def __init__(self, model: Denoiser) -> None:
        self.model = model

    def __call__(self, inputs: dict[str, np.ndarray]) -> np.ndarray:
        import torch

        self.model.eval()
        with torch.no_grad():
            return self.model(*(torch.from_numpy(inputs[k]) for k in INPUTS)).numpy()
