from pathlib import Path

import numpy as np
import pytest

from gesticulate.style.wordnet import DEFAULT_ROOT

if not (DEFAULT_ROOT / "index.adj").is_file():
    pytest.skip("Debian's wordnet-base is not installed", allow_module_level=True)

from gesticulate.style.gamma import OMEGA, auto_gamma, guidance_blend
from gesticulate.style.prompts import STYLE_PROMPTS, canonical_style, style_prompt_table
from gesticulate.text.encoder import default_encoder


@pytest.fixture(scope="module")
def enc():
    return default_encoder()


@pytest.mark.parametrize(
    ("prompt", "conflicting", "agreeing"),
    [
        ("energetic", "I am so exhausted, I just want to lie down and sleep.", "Let us go, this is amazing, I cannot wait!"),
        ("sad", "This is the best day ever, I am so glad.", "I lost my dog and I miss him terribly."),
        ("tense", "I feel so relaxed and calm today.", "Everything is stressful and I am nervous."),
        ("happy", "I lost my dog and I miss him terribly.", "This is the best day ever, I am so glad."),
    ],
)
def test_gamma_is_higher_where_prompt_and_transcript_conflict(enc, prompt: str, conflicting: str, agreeing: str) -> None:
    hi = auto_gamma(conflicting, prompt, enc)
    lo = auto_gamma(agreeing, prompt, enc)
    assert hi.gamma > lo.gamma
    assert 0.0 <= lo.gamma <= hi.gamma <= 1.0


def test_gamma_follows_equation_24(enc) -> None:
    r = auto_gamma("I am so tired.", "energetic", enc)
    assert r.inverted_prompt == "lethargic"
    assert r.gamma == pytest.approx(OMEGA * (1 - r.similarity) + (1 - OMEGA) * r.similarity)
    assert auto_gamma("", "energetic", enc).gamma == pytest.approx(OMEGA)


def test_guidance_blend_is_equation_23() -> None:
    a, b = np.ones(3), np.zeros(3)
    np.testing.assert_allclose(guidance_blend(a, b, 0.25), 0.75)
    np.testing.assert_allclose(guidance_blend(a, b, 0.0), a)


def test_every_bandai_label_has_prompts_and_paraphrases_land_near_them(enc) -> None:
    labels = {"normal", "happy", "sad", "angry", "proud", "not-confident", "masculinity", "feminine", "childish", "old",
              "tired", "active", "musical", "giant", "chimpira", "elderly", "exhausted", "masculine", "youthful"}
    assert labels <= set(STYLE_PROMPTS)
    texts, emb, rows = style_prompt_table(enc)
    assert emb.shape == (len(texts), 384)
    query = enc.embed(["excited", "tired and sad", "like a confident teacher"])
    best = [texts[int(np.argmax(emb @ q))] for q in query]
    owner = {texts[i]: label for label, idx in rows.items() for i in idx}
    assert canonical_style(owner[best[0]]) == "active"
    assert canonical_style(owner[best[1]]) in {"tired", "sad"}
    assert owner[best[2]] == "proud"
    assert canonical_style("elderly") == "old"


MODEL = Path(__file__).resolve().parents[2] / "models" / "generator"


@pytest.mark.skipif(not (MODEL / "denoiser.onnx").is_file(), reason="no shipped generator in models/generator")
def test_auto_gamma_weakens_the_style_of_the_shipped_model_where_the_transcript_conflicts(enc) -> None:
    # The same windows sampled with the gamma eq. 24 gives for an agreeing and for a
    # conflicting transcript: the conflicting one must stay closer to the unstyled motion.
    from gesticulate.diffusion.sampler import Conditions, Generator

    gen = Generator.load(MODEL)
    style = enc.embed(["energetic"])[0]
    agree = auto_gamma("Let us go, this is amazing, I cannot wait!", "energetic", enc).gamma
    conflict = auto_gamma("I am so exhausted, I just want to lie down and sleep.", "energetic", enc).gamma

    def run(gamma: float, styled: bool = True) -> np.ndarray:
        cond = Conditions(None, None, style if styled else None, gamma)
        return np.stack([gen.sample_features(cond, gen.cfg.window, None, 8, np.random.default_rng(s)) for s in range(3)])

    plain = run(0.0, styled=False)
    d_agree, d_conflict = (float(np.abs(run(g) - plain).mean()) for g in (agree, conflict))
    assert agree < conflict
    assert d_conflict < d_agree
