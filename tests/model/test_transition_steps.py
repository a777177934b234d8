"""State changes counted in contact events (segment.transition_steps) in a tight peg-in-hole.

In the builtin peg-in-hole the hole is so tight that, at 0.5 mm / 0.3 deg noise, a vertex on
the left wall and a vertex on the right wall explain the frames of the descent about equally
well. With every state change costing one switch, the Viterbi path at 64 frames put a run of
7-8 frames on the wrong wall and then changed to the right wall's flush edge, a change no
motion makes in one event (seeds 4 and 6: 90% and 87.5% of frames right, wrong sequence).
"""

import math

import numpy as np
import pytest

from apo_contacts.contacts import Contact
from apo_cspace.evaluate import score_model
from apo_cspace.incremental import IncrementalModeler
from apo_cspace.model import ModelParams, build_model, scene_features
from apo_cspace.segment import SegmentParams, viterbi
from apo_cspace.select import FREE
from apo_cspace.states import state_steps
from apo_cspace.synth import generate, load_builtin

LEFT_CORNER = Contact("ev", "peg/e3", "left/v2")
RIGHT_WALL = Contact("ve", "peg/v1", "right/e3")
RIGHT_FLUSH = Contact("ee", "peg/e1", "right/e3")
LEFT_FLUSH = Contact("ee", "peg/e3", "left/e1")
FLOOR = Contact("ee", "peg/e0", "floor/e2")
LEFT_VERTEX = Contact("ve", "peg/v0", "left/e2")


def _steps(states):
    scene, _ = load_builtin("peg-in-hole")
    table, features = scene_features(scene)
    return state_steps(table, features, [frozenset(s) for s in states])


def test_events_between_peg_in_hole_states():
    states = [FREE, {LEFT_CORNER}, {RIGHT_WALL}, {LEFT_CORNER, RIGHT_WALL}, {RIGHT_FLUSH},
              {LEFT_FLUSH}, {FLOOR, RIGHT_FLUSH}]
    steps = _steps(states)
    assert np.all(np.diag(steps) == 0) and np.array_equal(steps, steps.T)
    assert steps[1, 3] == steps[2, 3] == 1  # a contact made or lost
    assert steps[2, 4] == 1  # the vertex's edge turns flush on its wall
    assert steps[4, 6] == 1 and steps[0, 1] == 1
    assert steps[1, 2] == 2  # one wall for the other: two contact points, even where both hold
    assert steps[1, 4] == 2  # a corner of one wall to flush on the other: no configuration has both
    assert steps[4, 5] == 2 and steps[5, 6] == 2  # flush on one wall to flush on the other
    assert steps[0, 3] == 2  # two contacts are not made at the same instant
    # the peg's vertex slides over the hole's corner and its edge then rests on that corner
    assert _steps([{LEFT_VERTEX}, {LEFT_CORNER}])[0, 1] == 1


def test_viterbi_charges_each_event():
    # states 0 and 1 fit equally well before frame 10, only 2 after; 2 is one event from 0, two from 1
    cost = np.full((20, 3), 100.0)
    cost[:10, 0] = cost[:10, 1] = 5.0
    cost[:5, 1] = 4.0  # state 1 slightly better early on
    cost[10:, 2] = 0.0
    steps = np.array([[0, 1, 1], [1, 0, 2], [1, 2, 0]])
    params = SegmentParams(switch_cost=10.0, outlier_cost=50.0)
    assert viterbi(cost, params)[0] == 1  # one switch each: the early advantage wins
    assert list(viterbi(cost, params, steps)) == [0] * 10 + [2] * 10


# seed 6: the loss of the left corner lands 3 frames late since the boundary fit has a
# kink term (boundary.py), one of 40 far frames wrong: that contact's residual moves 0.1 mm
# a frame and the velocity kinks by 0.4 mm a frame under 0.5 mm noise, and this draw fits
# best 3 frames late. The sequence, which this test is about, is right.
@pytest.mark.parametrize("seed,accuracy", [(4, 0.98), (6, 0.975)])
def test_tight_hole_runs_stay_on_the_right_wall(seed, accuracy):
    scene, motion = load_builtin("peg-in-hole")
    demo = generate(scene, motion, np.random.default_rng(seed), sigma_xy=0.0005,
                    sigma_theta=math.radians(0.3), frames=64)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
    score = score_model(scene, demo, model)
    assert score.sequence_ok, [sorted(map(str, s)) for s in score.model_sequence]
    assert score.contact_accuracy >= accuracy
    inc = IncrementalModeler(scene)
    for t, q in zip(demo.t, demo.observed, strict=True):
        inc.add(t, q)
    again = inc.finish()
    assert [s.state for s in again.segments] == [s.state for s in model.segments]
    np.testing.assert_array_equal(again.corrected, model.corrected)


@pytest.mark.parametrize("name", ["peg-in-hole", "peg-in-hole-tilted"])
def test_a_seated_peg_does_not_jump_to_the_other_bottom_corner(name):
    """400 frames, seed 24: the last 3 frames' noise favoured the left bottom corner's vertex by
    0.6 more than the two switches of a direct jump from the right one, which takes no time
    only if the two vertices met. They do not (the peg would cross the floor): every direct
    change between them and their other names is forbidden and the path must pay for frames
    on the floor; it stays in the right corner."""
    scene, motion = load_builtin(name)
    demo = generate(scene, motion, np.random.default_rng(24), sigma_xy=0.0005, sigma_theta=math.radians(0.3), frames=400)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
    score = score_model(scene, demo, model)
    assert score.sequence_ok, [sorted(map(str, s)) for s in score.model_sequence[-2:]]
    assert model.segments[-1].state == frozenset({FLOOR, RIGHT_FLUSH})
