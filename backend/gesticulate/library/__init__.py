"""The multimodal semantic gesture library: units of motion, text and speech (paper 3.1)."""

from gesticulate.library.store import GestureLibrary, GestureUnit, Speech, load_library

__all__ = ["GestureLibrary", "GestureUnit", "Speech", "load_library"]
