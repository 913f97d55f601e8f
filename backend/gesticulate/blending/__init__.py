"""Joining retrieved units and generated motion: clips on the timeline, cross-fades (eq. 25),
seam resampling (eq. 26), and the smoothness measures seams are held to."""
