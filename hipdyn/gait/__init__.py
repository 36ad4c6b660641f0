"""Gait input: the cycle object, the built-in ISO 14242-1 cycle and file readers."""

from hipdyn.gait.cycle import ANGLE_NAMES, EULER_SEQUENCE, FORCE_FRAMES, GaitCycle
from hipdyn.gait.iso14242 import BUILTIN, iso14242_1

__all__ = ["ANGLE_NAMES", "BUILTIN", "EULER_SEQUENCE", "FORCE_FRAMES", "GaitCycle", "iso14242_1"]
