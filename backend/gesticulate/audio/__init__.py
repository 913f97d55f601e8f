"""Speech audio: acoustic features at the motion frame rate (``features``); decoding lives in ``decode``."""
