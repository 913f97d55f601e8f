"""A tiny generator configuration for fast tests."""

from gesticulate.diffusion.config import GeneratorConfig


def small_config() -> GeneratorConfig:
    # On the 315 features themselves (no basis), so that tests can hand it any normaliser.
    return GeneratorConfig(motion_dim=315, basis_dims=0, d_model=32, heads=4, layers=2, paan_dim=16, style_tokens=4,
                           window=40, seed_frames=10, train_steps=100, sample_steps=5, dropout=0.0)
