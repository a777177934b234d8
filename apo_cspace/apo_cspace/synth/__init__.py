"""Synthetic demonstrations: scripted compliant motions in bundled scenes, with noise.

``generate(scene, motion, rng, ...) -> Demo``; ``load_builtin(name) -> (scene, motion)``;
motion file format in ``apo_cspace.synth.motion``.
"""

from apo_cspace.synth.demo import Demo, Segment, generate, min_jerk, sample_times
from apo_cspace.synth.io import (
    builtin_motion_path,
    builtin_names,
    builtin_scene_path,
    load_builtin,
    observations_csv,
    peg_in_hole_with_clearance,
    peg_in_hole_with_extra_vertices,
    save_observations_csv,
    save_truth_json,
    truth_json,
)
from apo_cspace.synth.motion import Motion, load_motion, motion_from_json

__all__ = [
    "Demo",
    "Segment",
    "generate",
    "min_jerk",
    "sample_times",
    "builtin_motion_path",
    "builtin_names",
    "builtin_scene_path",
    "load_builtin",
    "observations_csv",
    "peg_in_hole_with_clearance",
    "peg_in_hole_with_extra_vertices",
    "save_observations_csv",
    "save_truth_json",
    "truth_json",
    "Motion",
    "load_motion",
    "motion_from_json",
]
