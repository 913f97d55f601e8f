"""Motion core: the Motion type, rotation maths, kinematics, resampling and mirroring."""

from gesticulate.motion.kinematics import forward_kinematics, global_rotations, local_from_global
from gesticulate.motion.motion import Motion, mirror, resample

__all__ = ["Motion", "forward_kinematics", "global_rotations", "local_from_global", "mirror", "resample"]
