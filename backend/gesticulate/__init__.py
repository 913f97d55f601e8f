"""Gesticulate: speech in, 3D body gestures out."""

__version__ = "0.1.0"
