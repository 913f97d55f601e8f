from dataclasses import replace

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gesticulate.retrieval.batches import MotionStats  # noqa: E402
from gesticulate.retrieval.config import RetrievalConfig, TrainConfig, ablation  # noqa: E402
from gesticulate.retrieval.export import MOTION_ONNX, SPEECH_ONNX, export_onnx  # noqa: E402
from gesticulate.retrieval.inference import SpeechQueryEncoder  # noqa: E402
from gesticulate.retrieval.model import RetrievalModel  # noqa: E402
from gesticulate.retrieval.train import CHECKPOINT, CONFIG  # noqa: E402


def _save(cfg: RetrievalConfig, folder) -> tuple[RetrievalModel, MotionStats]:
    torch.manual_seed(0)
    model = RetrievalModel(cfg.model).eval()
    dim = cfg.model.motion_dim
    basis = np.random.default_rng(1).normal(size=(dim, cfg.model.motion_pca)).astype(np.float32)
    stats = MotionStats(np.linspace(-1, 1, dim).astype(np.float32), np.full(dim, 2.0, np.float32), basis)
    folder.mkdir(parents=True)
    cfg.save(folder / CONFIG)
    ck = {"model": model.state_dict(), "motion_mean": stats.mean, "motion_std": stats.std, "motion_basis": stats.basis}
    torch.save(ck, folder / CHECKPOINT)
    return model, stats


@pytest.mark.parametrize("variant", ["full", "no_audio", "no_keywords"])
def test_onnx_encoders_match_torch_at_any_length(tmp_path, variant) -> None:
    import onnxruntime as ort

    from gesticulate.retrieval.evaluate import load_null

    base = RetrievalConfig(model=replace(RetrievalConfig().model, n_keywords=7), train=TrainConfig(minutes=0.0))
    cfg = ablation(variant, replace(base, model=replace(base.model, width=32, frame_dim=16, seg_dim=24)))
    model, stats = _save(cfg, tmp_path / "ck")
    export_onnx(tmp_path / "ck", tmp_path / "onnx")
    assert RetrievalConfig.load(tmp_path / "onnx" / "config.json") == cfg
    speech = SpeechQueryEncoder(tmp_path / "onnx" / SPEECH_ONNX)
    motion = ort.InferenceSession(str(tmp_path / "onnx" / MOTION_ONNX), providers=["CPUExecutionProvider"])
    rng = np.random.default_rng(0)
    np.testing.assert_allclose(load_null(tmp_path / "onnx"), model.null_point().detach().numpy(), atol=1e-6)
    for t in (17, 93, 700):
        a, x = rng.normal(size=(t, 44)).astype(np.float32), rng.normal(size=(t, 384)).astype(np.float32)
        s, m = rng.normal(size=384).astype(np.float32), rng.normal(size=(t, cfg.model.motion_dim)).astype(np.float32)
        k = (rng.random(7) < 0.3).astype(np.float32)
        frames, seg = speech.encode(a, x, s, k)
        with torch.no_grad():
            tf, ts = model.speech(torch.from_numpy(a)[None], torch.from_numpy(x)[None], torch.from_numpy(s)[None], None,
                                  torch.from_numpy(k)[None])
            mf, ms = model.motion(torch.from_numpy(stats.apply(m))[None])
        assert frames.shape == (t, 16) and seg.shape == (24,)
        np.testing.assert_allclose(frames, tf[0].numpy(), atol=1e-4)
        np.testing.assert_allclose(seg, ts[0].numpy(), atol=1e-4)
        of, os_ = motion.run(None, {"motion": m[None]})
        np.testing.assert_allclose(of[0], mf[0].numpy(), atol=1e-4)
        np.testing.assert_allclose(os_[0], ms[0].numpy(), atol=1e-4)


def test_config_round_trips_through_json(tmp_path) -> None:
    cfg = ablation("no_distill", RetrievalConfig())
    cfg.save(tmp_path / "c.json")
    assert RetrievalConfig.load(tmp_path / "c.json") == cfg
    assert not cfg.loss.distill and cfg.loss.lam4 == 0.8 and cfg.loss.lam1 == cfg.loss.lam2 == 0.7


def test_time_features_tell_frames_apart_and_respect_padding() -> None:
    from gesticulate.retrieval.model import TimeFeatures

    tf = TimeFeatures((0.5, 2.0), 8)
    x = torch.zeros(2, 50, 3)
    pad = torch.zeros(2, 50, dtype=torch.bool)
    pad[1, 30:] = True
    with torch.no_grad():
        f = tf(x, pad)
        short = tf(torch.zeros(1, 30, 3), None)
    assert f.shape == (2, 8, 50)
    # A padded clip gives the features of the same clip without padding (time to the end counts valid frames).
    torch.testing.assert_close(f[1, :, :30], short[0])
    assert not torch.allclose(f[0, :, 10], f[0, :, 20])
