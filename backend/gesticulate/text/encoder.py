"""all-MiniLM-L6-v2 at run time: onnxruntime + the ``tokenizers`` package, no torch.

``embed`` gives sentence embeddings as sentence-transformers does (mean of the last hidden
states over real tokens, L2-normalised); ``word_features`` gives one contextual vector per
word (the mean of its word pieces), for word-aligned frame features.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from gesticulate.paths import MODELS_DIR

if TYPE_CHECKING:
    import onnxruntime as ort
    from tokenizers import Tokenizer

DEFAULT_DIR = MODELS_DIR / "text"
EMBED_DIM = 384
MAX_TOKENS = 256  # the length the sentence model was trained on
Array = NDArray[np.float32]


@dataclass
class TextEncoder:
    model_dir: Path = DEFAULT_DIR
    threads: int = 1
    tokenizer_dir: Path | None = None  # None: the model's own folder (a tuned copy shares the base model's)
    _session: ort.InferenceSession = field(init=False, repr=False)
    _tokenizer: Tokenizer = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import onnxruntime as ort
        from tokenizers import Tokenizer

        onnx_path = self.model_dir / "minilm-l6-v2.onnx"
        if not onnx_path.is_file():
            raise FileNotFoundError(f"{onnx_path} is missing: run `python -m gesticulate.text.export`")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = self.threads
        self._session = ort.InferenceSession(str(onnx_path), opts, providers=["CPUExecutionProvider"])
        tok = Tokenizer.from_file(str((self.tokenizer_dir or self.model_dir) / "tokenizer.json"))
        tok.enable_truncation(MAX_TOKENS)
        tok.no_padding()
        self._tokenizer = tok

    def _hidden(self, ids: list[int]) -> Array:
        arr = np.asarray([ids], dtype=np.int64)
        out = self._session.run(None, {"input_ids": arr, "attention_mask": np.ones_like(arr)})[0]
        return out[0].astype(np.float32)

    def embed(self, texts: list[str]) -> Array:
        """(N, 384) unit vectors; an empty text gives the zero vector."""
        out = np.zeros((len(texts), EMBED_DIM), dtype=np.float32)
        for i, text in enumerate(texts):
            if not text.strip():
                continue
            hidden = self._hidden(self._tokenizer.encode(text).ids)
            v = hidden.mean(axis=0)
            out[i] = v / max(float(np.linalg.norm(v)), 1e-12)
        return out

    def embed_with_words(self, words: list[str]) -> tuple[Array, Array]:
        """``embed([" ".join(words)])[0]`` and ``word_features(words)`` from one pass of the model when they share tokens."""
        joined = " ".join(words)
        enc = self._tokenizer.encode(words, is_pretokenized=True)
        if not joined.strip() or len(words) > 96 or enc.ids != self._tokenizer.encode(joined).ids:
            return self.embed([joined])[0], self.word_features(words)
        hidden = self._hidden(enc.ids)
        v = hidden.mean(axis=0)
        sentence = v / max(float(np.linalg.norm(v)), 1e-12)
        return sentence.astype(np.float32), _pool_words(hidden, enc.word_ids, len(words))

    def word_features(self, words: list[str], chunk: int = 96) -> Array:
        """(len(words), 384): each word's contextual vector, words taken in chunks that fit the model."""
        out = np.zeros((len(words), EMBED_DIM), dtype=np.float32)
        for start in range(0, len(words), chunk):
            part = words[start : start + chunk]
            enc = self._tokenizer.encode(part, is_pretokenized=True)
            out[start : start + len(part)] = _pool_words(self._hidden(enc.ids), enc.word_ids, len(part))
        return out


def _pool_words(hidden: Array, word_ids: list[int | None], n_words: int) -> Array:
    """Mean of each word's token states."""
    sums = np.zeros((n_words, EMBED_DIM), dtype=np.float32)
    counts = np.zeros(n_words)
    for tok, wid in enumerate(word_ids):
        if wid is not None:
            sums[wid] += hidden[tok]
            counts[wid] += 1
    sums /= np.maximum(counts, 1)[:, None]  # in place: the result stays float32
    return sums


@lru_cache(maxsize=2)
def default_encoder(model_dir: str = str(DEFAULT_DIR)) -> TextEncoder:
    return TextEncoder(Path(model_dir))


def cosine(a: NDArray, b: NDArray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return 0.0 if na == 0 or nb == 0 else float(np.dot(a, b) / (na * nb))
