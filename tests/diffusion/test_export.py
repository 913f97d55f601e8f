"""The ONNX export and the numpy + onnxruntime sampler against the torch model.

Tolerance: the same sampling loop driven by onnxruntime and by torch (fp32) gives joint
rotations within 1e-4 (quaternion components) and root positions within 1e-3 cm.
"""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.constants import FPS  # noqa: E402
from gesticulate.diffusion.export import TorchDenoise, example_inputs, export_denoiser  # noqa: E402
from gesticulate.diffusion.model import Denoiser  # noqa: E402
from gesticulate.diffusion.representation import Normalizer  # noqa: E402
from gesticulate.diffusion.sampler import Conditions, Generator, onnx_denoiser  # noqa: E402
from gesticulate.pipeline.conditions import build_conditions  # noqa: E402
from gesticulate.transcript.words import Word  # noqa: E402
from tests.diffusion.small import small_config  # noqa: E402


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory):
    cfg = small_config()
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    folder = tmp_path_factory.mktemp("gen")
    export_denoiser(model, cfg, folder / "denoiser.onnx")
    rng = np.random.default_rng(0)
    normalizer = Normalizer(rng.standard_normal(cfg.motion_dim) * 0.1, np.full(cfg.motion_dim, 0.2))
    return cfg, model, folder, normalizer


def test_onnx_matches_torch_on_one_call(exported) -> None:
    cfg, model, folder, _ = exported
    inputs = example_inputs(cfg, batch=3)
    np.testing.assert_allclose(onnx_denoiser(folder / "denoiser.onnx")(inputs), TorchDenoise(model)(inputs), atol=1e-4)


@pytest.mark.parametrize("gamma", [0.3, -1.0])
def test_runtime_sampler_matches_torch_sampler(exported, gamma: float) -> None:
    cfg, model, folder, normalizer = exported
    from gesticulate.text.encoder import default_encoder

    enc = default_encoder()
    rng = np.random.default_rng(1)
    audio = rng.standard_normal((95, 44)).astype(np.float32)
    words = [Word("hello", 0.2, 0.6), Word("there", 0.7, 1.1)]
    cond, choice = build_conditions(audio, words, "excited", gamma, enc, FPS)
    runs = []
    for denoise in (onnx_denoiser(folder / "denoiser.onnx"), TorchDenoise(model)):
        gen = Generator(cfg, normalizer, denoise)
        feats = gen.sample_features(cond, 95, gen.seed_features(None), 4, np.random.default_rng(7))
        runs.append(gen.decode_motion(feats))
    a, b = runs
    assert a.num_frames == b.num_frames == 95 and choice.gamma == gamma
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-4)
    np.testing.assert_allclose(a.root_positions, b.root_positions, atol=1e-3)


def test_windows_join_through_the_seed_frames(exported) -> None:
    cfg, _, folder, normalizer = exported
    gen = Generator(cfg, normalizer, onnx_denoiser(folder / "denoiser.onnx"))
    rng = np.random.default_rng(0)
    feats = gen.sample_features(
        Conditions(None, None, None, 0.0),
        100, None, 3, rng,
    )
    assert feats.shape == (100, cfg.motion_dim)
    def continued(seed: np.ndarray | None) -> np.ndarray:
        return gen.sample_features(Conditions(None, None, None, 0.0), 50, seed, 3, np.random.default_rng(5))

    seeded = continued(feats[-cfg.seed_frames :])
    # 50 new frames that depend on the seed frames they continue.
    assert seeded.shape == (50, cfg.motion_dim)
    np.testing.assert_array_equal(seeded, continued(feats[-cfg.seed_frames :]))
    assert np.abs(seeded - continued(None)).max() > 1e-3


def test_export_is_fp32_onnx(exported) -> None:
    import onnx

    _, _, folder, _ = exported
    model = onnx.load(str(Path(folder) / "denoiser.onnx"))
    assert model.graph.input[0].type.tensor_type.elem_type == onnx.TensorProto.FLOAT


def test_sampler_on_basis_axes_returns_full_features_and_known_frames_exactly(tmp_path: Path) -> None:
    from dataclasses import replace

    from gesticulate.diffusion.representation import MotionBasis

    cfg = replace(small_config(), motion_dim=12, basis_dims=12, smooth_frames=2.0)
    torch.manual_seed(0)
    model = Denoiser(cfg).eval()
    export_denoiser(model, cfg, tmp_path / "denoiser.onnx")
    rng = np.random.default_rng(3)
    raw = rng.standard_normal((500, 12)) @ rng.standard_normal((12, 315)) * 0.1
    normalizer = Normalizer.fit(raw)
    basis = MotionBasis.fit(normalizer.encode(raw), normalizer, 12)
    runs = []
    known = normalizer.encode(raw[:90]).astype(np.float32) + 0.5  # off the axes: must still come back as given
    mask = np.zeros(90, bool)
    mask[30:50] = True
    for denoise in (onnx_denoiser(tmp_path / "denoiser.onnx"), TorchDenoise(model)):
        gen = Generator(cfg, normalizer, denoise, basis)
        assert gen.feature_dim == 315
        feats = gen.sample_features(Conditions(None, None, None, 0.0), 90, None, 3, np.random.default_rng(0), known, mask)
        assert feats.shape == (90, 315)
        np.testing.assert_array_equal(feats[30:50], known[30:50])
        runs.append(feats)
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-3)


def test_generator_refuses_a_basis_config_without_its_basis(exported) -> None:
    from dataclasses import replace

    cfg, _, folder, normalizer = exported
    with pytest.raises(ValueError, match="basis"):
        Generator(replace(cfg, motion_dim=12, basis_dims=12), normalizer, onnx_denoiser(folder / "denoiser.onnx"))


def test_audio_guidance_changes_the_motion_only_where_speech_is_given(exported) -> None:
    from dataclasses import replace

    cfg, model, folder, normalizer = exported
    audio = np.random.default_rng(4).standard_normal((60, 44)).astype(np.float32)
    runs = {}
    for w in (0.0, 1.5):
        gen = Generator(replace(cfg, audio_guidance=w), normalizer, onnx_denoiser(folder / "denoiser.onnx"))
        for name, a in (("speech", audio), ("none", None)):
            runs[w, name] = gen.sample_features(Conditions(a, None, None, 0.0), 60, None, 3, np.random.default_rng(0))
    assert np.abs(runs[1.5, "speech"] - runs[0.0, "speech"]).max() > 1e-3
    np.testing.assert_array_equal(runs[1.5, "none"], runs[0.0, "none"])
    torch_gen = Generator(replace(cfg, audio_guidance=1.5), normalizer, TorchDenoise(model))
    with_torch = torch_gen.sample_features(Conditions(audio, None, None, 0.0), 60, None, 3, np.random.default_rng(0))
    np.testing.assert_allclose(with_torch, runs[1.5, "speech"], atol=1e-3)
