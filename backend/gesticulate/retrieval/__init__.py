"""Hierarchical contrastive retrieval of gesture units from speech (paper 3.2).

Training and export (``train``, ``export``, ``model``, ``losses``) need torch; run-time
retrieval (``inference``) needs numpy and onnxruntime only.
"""
