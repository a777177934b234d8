"""The modeled path stays out of the fixed parts along every interval between its samples,
as the executor checks it (apo_execution.validate), not only at the samples."""

import math
import zlib

import numpy as np
import pytest

from apo_contacts.collision import penetration_depth
from apo_contacts.features import FeatureTable
from apo_cspace.model import ModelParams, build_model, max_penetration
from apo_cspace.pathclear import interval_depth
from apo_cspace.synth import generate, peg_in_hole_with_clearance
from apo_cspace.synth.motion import motion_from_json

# The wall-following insertion of `apo bench execution`'s generated grid (its data file
# peg-in-hole-wall.json), here so the test does not depend on the bench's files.
WALL_MOTION = {
    "name": "peg-in-hole-wall", "scene": "peg-in-hole", "frames": 64, "start": [-0.04, 0.04, 0.0],
    "legs": [
        {"name": "approach", "duration": 1.5, "free": [[0.0, 0.004, 0.0], [0.0, -0.012, 0.0]]},
        {"name": "find-wall", "duration": 0.8, "free": [[0.003, -0.012, 0.0]],
         "until": {"made": {"kind": "ee", "moving": "peg/e1", "fixed": "right/e3"}}},
        {"name": "slide-down-wall", "duration": 1.5,
         "contacts": [{"kind": "ee", "moving": "peg/e1", "fixed": "right/e3"}],
         "target": [0.003, -0.06, 0.0],
         "until": {"made": {"kind": "ee", "moving": "peg/e0", "fixed": "floor/e2"}}},
        {"name": "centre-on-floor", "duration": 1.0,
         "contacts": [{"kind": "ee", "moving": "peg/e0", "fixed": "floor/e2"}],
         "target": [0.0, -0.05, 0.0]},
    ],
}


def _clearance_scene(clearance_m):
    """The bundled peg-in-hole with its hole walls moved to a total clearance (as the bench)."""
    return peg_in_hole_with_clearance(clearance_m)


def _bench_demo(clearance_mm, sigma_xy, sigma_theta, seed):
    """The bench grid's demonstration of one (clearance, noise, seed) cell (its seed sequence)."""
    scene = _clearance_scene(clearance_mm * 1e-3)
    motion = motion_from_json(WALL_MOTION, FeatureTable(scene))
    words = [zlib.crc32(b"grid"), int(round(clearance_mm * 1e3)), int(round(sigma_xy * 1e6)),
             int(round(math.degrees(sigma_theta) * 1e3)), seed]
    rng = np.random.default_rng(np.random.SeedSequence([20240611, len(words), *words]))
    return scene, generate(scene, motion, rng=rng, sigma_xy=sigma_xy, sigma_theta=sigma_theta)


def test_interval_depth_sees_a_corner_cut_between_free_samples():
    scene = _clearance_scene(1e-3)
    table = FeatureTable(scene)
    # peg 0.9 mm left of centre (the play is 0.5 mm a side), first above the hole's top, then in it on
    # the centre line: both samples are free, the straight interval cuts the left wall's corner
    q = np.array([[-0.0009, 0.0001, 0.0], [0.0, -0.0005, 0.0]])
    assert penetration_depth(table, q).max() == 0.0
    assert interval_depth(table, q)[0] > 1e-5


# Cells that penetrated before the path was cleared between samples: seed 0 at 1.0 mm, the
# executor's refusal (0.123 mm between samples 33 and 34: the free approach cutting the left
# wall's top corner); seed 10 at 0.5 mm noise (a free fit overshooting 0.85 mm into the right
# wall before the transition onto the left one); seed 14 at 0.6 mm clearance (0.65 mm).
@pytest.mark.parametrize("cell", [(1.0, 0.001, math.radians(0.6), 0), (1.0, 0.0005, math.radians(0.3), 10),
                                  (0.6, 0.001, math.radians(0.6), 14)])
def test_modeled_path_does_not_cut_into_a_part_between_samples(cell):
    scene, demo = _bench_demo(*cell)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, cell[1]))
    table = FeatureTable(scene)
    assert interval_depth(table, model.path[:, 1:], step=1e-5).max() <= 1e-6
    assert max_penetration(scene, model) <= 1e-6
    assert not any(s.infeasible for s in model.segments)
    assert np.all(np.diff(model.path[:, 0]) >= 0)
    # the path still starts and ends where the segments do
    assert np.allclose(model.path[0, 1:], model.segments[0].start)
    assert np.allclose(model.path[-1, 1:], model.segments[-1].end)
