"""How a model's segments end: a short run at a demonstration's end whose noise hides a contact.

The demonstration below (after the execution bench's wall-following insertion) slides a peg
down the hole's right wall into the corner and then moves it off the wall along the floor.
At 1 mm / 0.6 deg noise some frames of the last moves are seen 2 mm above the floor, where
the floor contact is not detected: those frames had no candidate with it, so the model ended
on the wall alone and extrapolated a climb that never happened (seed 4), or jumped to the
other wall (seed 56).
"""

import math

import numpy as np
import pytest

from apo_contacts.contacts import Contact
from apo_contacts.features import FeatureTable
from apo_cspace.incremental import IncrementalModeler
from apo_cspace.model import ModelParams, build_model, scene_features
from apo_cspace.resegment import with_neighbour_states
from apo_cspace.segment import Segmentation, SegmentParams, segment_costs
from apo_cspace.select import FREE, SelectionParams
from apo_cspace.synth import generate, peg_in_hole_with_clearance
from apo_cspace.synth.motion import motion_from_json

SIGMA_XY = 0.001
SIGMA_THETA = math.radians(0.6)
CLEARANCE = 0.001
WALL = {"kind": "ee", "moving": "peg/e1", "fixed": "right/e3"}
FLOOR = {"kind": "ee", "moving": "peg/e0", "fixed": "floor/e2"}
MOTION = {
    "name": "wall-corner-floor", "scene": "peg-in-hole", "frames": 64, "start": [-0.04, 0.04, 0.0],
    "legs": [
        {"name": "approach", "duration": 1.5, "free": [[0.0, 0.004, 0.0], [0.0, -0.012, 0.0]]},
        {"name": "find-wall", "duration": 0.8, "free": [[0.003, -0.012, 0.0]], "until": {"made": WALL}},
        {"name": "slide-down-wall", "duration": 1.5, "contacts": [WALL], "target": [0.003, -0.06, 0.0],
         "until": {"made": FLOOR}},
        {"name": "off-the-wall", "duration": 1.0, "contacts": [FLOOR], "target": [0.0, -0.05, 0.0]},
    ],
}


def _scene():
    """The bundled peg-in-hole with its walls moved to a total clearance of CLEARANCE."""
    return peg_in_hole_with_clearance(CLEARANCE)


@pytest.fixture(scope="module")
def scene():
    return _scene()


def _demo(scene, seed):
    motion = motion_from_json(MOTION, FeatureTable(scene))
    return generate(scene, motion, rng=seed, sigma_xy=SIGMA_XY, sigma_theta=SIGMA_THETA)


@pytest.mark.parametrize("seed", [4, 56, 0])
def test_model_ends_where_the_demonstration_ends(scene, seed):
    demo = _demo(scene, seed)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, SIGMA_XY))
    end, true = model.path[-1, 1:], demo.true_poses[-1]
    # The last move (0.5 mm along the floor) is below the noise, so the corner is as good an
    # end as the truth; a climb up the wall or a jump to the other wall is not.
    assert math.hypot(*(end[:2] - true[:2])) <= 0.6e-3 + 1e-9
    assert abs(end[2] - true[2]) <= math.radians(1.0)
    assert {c.fixed for c in model.segments[-1].state} >= {"floor/e2"}


def test_incremental_finish_equals_build_model_on_a_contact_hidden_end(scene):
    demo = _demo(scene, 4)
    params = ModelParams.for_scene(scene, SIGMA_XY)
    inc = IncrementalModeler(scene, params)
    for t, q in zip(demo.t, demo.observed, strict=True):
        inc.add(t, q)
    a, b = inc.finish(), build_model(scene, demo.t, demo.observed, params)
    assert [(s.state, s.first, s.last) for s in a.segments] == [(s.state, s.first, s.last) for s in b.segments]
    np.testing.assert_array_equal(a.path, b.path)


def test_run_without_its_neighbours_contact_is_scored_for_it(scene):
    """Frames where the vertex was no candidate are scored for it and join it when it explains them."""
    table, features = scene_features(scene)
    demo = _demo(scene, 4)
    vertex = features.get(frozenset([Contact("ee", "peg/e1", "right/e3"), Contact("ee", "peg/e0", "floor/e2")]))
    wall = features.get(frozenset(c for c in vertex.contacts if c.fixed == "right/e3"))
    states = [FREE, wall.contacts, vertex.contacts]
    n = 8
    q = vertex.project(demo.true_poses[-n:]) + np.array([0.0, 0.6 * SIGMA_XY, 0.0])  # seen above the floor
    cost = np.full((n, 3), np.inf)
    cost[:, 0] = 30.0
    cost[:, 1] = 4.0 + 0.36  # the wall: free along it (Occam 4 per dimension), 0.6 sigma off the floor
    cost[:3, 2] = 0.36  # the vertex was a candidate only in the first frames
    params = ModelParams(selection=SelectionParams(sigma=SIGMA_XY), segmentation=SegmentParams())
    seg = segment_costs(cost, params.segmentation)
    assert [r[0] for r in seg.runs] == [2, 1]
    done = with_neighbour_states(seg, states, table, features, q, params)
    assert isinstance(done, Segmentation)
    assert done.runs == [(2, 0, n - 1)]

