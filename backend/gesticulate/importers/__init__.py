"""Importers: real motion data of other rigs, retargeted onto the canonical skeleton."""
