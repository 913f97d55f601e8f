"""Words with times from speech: Praat TextGrids, pocketsphinx recognition and forced alignment."""

from gesticulate.transcript.align import AlignConfig, align
from gesticulate.transcript.recognize import RecognizerConfig, recognize
from gesticulate.transcript.textgrid import read_textgrid, read_textgrid_tiers
from gesticulate.transcript.words import Word, normalize_text, normalize_word

__all__ = [
    "AlignConfig",
    "RecognizerConfig",
    "Word",
    "align",
    "normalize_text",
    "normalize_word",
    "read_textgrid",
    "read_textgrid_tiers",
    "recognize",
]
