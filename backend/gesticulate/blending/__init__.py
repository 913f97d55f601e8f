"""Joining retrieved units and generated motion: clips on the timeline, held poses that take a share of
the generated motion, cross-fades (eq. 25), seam resampling (eq. 26), and the smoothness measures seams
are held to."""
