"""Measurements of the pipeline's parts (retargeting fidelity, ...)."""
