"""Diffusion generator: motion features, noise schedule, the ONNX run-time sampler.

Only numpy and onnxruntime are imported from here at run time; the torch model
(``model.py``) and its export (``export.py``) are for training.
"""
