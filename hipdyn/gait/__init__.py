"""Gait input: the cycle object, the built-in ISO 14242-1 cycle and file readers."""

from hipdyn.gait.csv_writer import write_hipdyn_csv
from hipdyn.gait.cycle import (
    ANGLE_NAMES,
    EULER_SEQUENCE,
    FORCE_FRAMES,
    GaitCycle,
    GaitTrial,
    body_weight_N,
    femur_to_pelvis,
    heel_strikes,
    mirror_left_to_right,
    newton_to_percent_bw,
    pelvis_to_femur,
    percent_bw_to_newton,
)
from hipdyn.gait.iso14242 import BUILTIN, iso14242_1
from hipdyn.gait.opensim import read_opensim, read_opensim_trial, read_storage
from hipdyn.gait.options import gait_for_case, gait_from_args, load_gait, prepare_gait
from hipdyn.gait.orthoload import hipdyn_to_orthoload, orthoload_to_hipdyn, read_orthoload_csv
from hipdyn.gait.orthoload_files import (
    read_orthoload_hip,
    read_orthoload_trial_csv,
    read_orthoload_xlsx,
)
from hipdyn.gait.readers import read_hipdyn_csv
from hipdyn.gait.seam import SeamBlend
from hipdyn.gait.strides import StrideSet, find_strides

__all__ = [
    "ANGLE_NAMES",
    "BUILTIN",
    "EULER_SEQUENCE",
    "FORCE_FRAMES",
    "GaitCycle",
    "GaitTrial",
    "SeamBlend",
    "StrideSet",
    "body_weight_N",
    "femur_to_pelvis",
    "find_strides",
    "gait_for_case",
    "gait_from_args",
    "heel_strikes",
    "hipdyn_to_orthoload",
    "iso14242_1",
    "load_gait",
    "mirror_left_to_right",
    "newton_to_percent_bw",
    "orthoload_to_hipdyn",
    "pelvis_to_femur",
    "percent_bw_to_newton",
    "prepare_gait",
    "read_hipdyn_csv",
    "read_opensim",
    "read_opensim_trial",
    "read_orthoload_csv",
    "read_orthoload_hip",
    "read_orthoload_trial_csv",
    "read_orthoload_xlsx",
    "read_storage",
    "write_hipdyn_csv",
]
