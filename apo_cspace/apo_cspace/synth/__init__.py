"""Synthetic demonstrations: scripted compliant motions in bundled scenes, with noise, and
physically simulated ones (a hand motion through quasi-static compliant contact).

``generate(scene, motion, rng, ...) -> Demo``; ``load_builtin(name) -> (scene, motion)``;
motion file format in ``apo_cspace.synth.motion``. Simulated: ``simulated_demo(scene, seed,
frames, sigma_mm) -> Demo``, ``simulated_demos(split, scenes, frames, sigmas, n)``, scenes
in ``SIM_SCENES``, seed sets in ``apo_cspace.synth.seeds`` (held-out never used for tuning).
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
from apo_cspace.synth.physical import SIGMA_LEVELS, simulated_demo, simulated_demos
from apo_cspace.synth.scenarios import SCENES as SIM_SCENES
from apo_cspace.synth.seeds import HELDOUT, TUNING, split_seeds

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
    "SIGMA_LEVELS",
    "SIM_SCENES",
    "simulated_demo",
    "simulated_demos",
    "HELDOUT",
    "TUNING",
    "split_seeds",
]
