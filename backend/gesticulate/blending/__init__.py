"""Joining motion pieces: weighted cross-fades (eq. 25) and seam smoothness measures."""
