"""Speech in, gestures out: the one function behind the CLI's ``synth`` and the web API's takes."""

from gesticulate.pipeline.synthesize import (
    STAGE_WEIGHTS,
    STAGES,
    SynthesisError,
    SynthesisRequest,
    SynthesisResult,
    Synthesizer,
)

__all__ = ["STAGES", "STAGE_WEIGHTS", "SynthesisError", "SynthesisRequest", "SynthesisResult", "Synthesizer"]
