"""Boundary refinement (boundary.py): signed hinge and kink fits, vertices passed through.

In the builtin peg-in-hole's tight hole the changing contact's residual moves 0.02-0.1 mm a
frame under 0.5 mm noise. Fitted to the residual's norm, the boundaries of the two-point
insert moved into the side where the contact holds by the whole window (seed 19 at 400
frames: 7, 5 and 4 frames off, 97.3% of frames right).
"""

import math

import numpy as np
import pytest

from apo_cspace.boundary import drop_transit_runs, hinge_sse, kink_sse, merge_passed_vertices
from apo_cspace.evaluate import score_model
from apo_cspace.model import ModelParams, build_model
from apo_cspace.synth import generate, load_builtin


def _model(name, frames, seed):
    scene, motion = load_builtin(name)
    demo = generate(scene, motion, np.random.default_rng(seed), sigma_xy=0.0005,
                    sigma_theta=math.radians(0.3), frames=frames)
    return scene, demo, build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))


def test_fits_are_least_at_the_true_kink():
    t = np.arange(40.0)
    tau = np.arange(10, 30) + 0.5
    gained = np.maximum(0.0, 20.5 - t)[:, None] * np.array([[0.3, -0.2]])  # rows of either sign
    assert tau[np.argmin(hinge_sse(t, gained, tau, True, np.array([True, False])))] == 20.5
    lost = np.maximum(0.0, t - 14.5)[:, None] * 0.1
    assert tau[np.argmin(hinge_sse(t, lost, tau, False, np.array([True])))] == 14.5
    path = np.column_stack([t, 2.0 * t - 3.0 * np.maximum(0.0, t - 17.5), np.ones_like(t)])
    assert tau[np.argmin(kink_sse(t, path, tau))] == 17.5


def test_a_positive_row_is_not_fitted_below_zero():
    t = np.arange(20.0)
    g = np.where(t < 10, -0.5, 0.0)[:, None]  # a "distance" that goes negative: no hinge
    sse = hinge_sse(t, g, np.array([9.5]), True, np.array([True]))
    assert sse[0] == pytest.approx(float(g[:, 0] @ g[:, 0]))


def test_flicker_through_a_vertex_becomes_one_boundary():
    a, c = frozenset({"ve"}), frozenset({"ee"})
    states = [a, a | c, c]
    runs = [(0, 0, 30), (1, 31, 33), (0, 34, 36), (1, 37, 39), (2, 40, 80)]
    assert merge_passed_vertices(runs, states, 10) == [(0, 0, 34), (2, 35, 80)]
    held = [(0, 0, 30), (1, 31, 45), (2, 46, 80)]
    assert merge_passed_vertices(held, states, 10) == held  # a long vertex run is a segment
    other = [a, frozenset({"vv"}), c]  # a state in between that is not where A and C meet
    assert merge_passed_vertices(runs[:2] + runs[4:], other, 10) == runs[:2] + runs[4:]


def test_slow_boundaries_in_the_tight_hole_land_within_two_frames():
    scene, demo, model = _model("peg-in-hole", 400, 19)
    score = score_model(scene, demo, model)
    assert score.sequence_ok
    truth = [i for i in range(1, len(demo.t)) if demo.true_contacts[i] != demo.true_contacts[i - 1]]
    off = [s.first - c for s, c in zip(model.segments[1:], truth, strict=True)]
    assert max(map(abs, off)) <= 2, off  # the norm fit: 7, 5 and 4 frames off
    assert score.contact_accuracy >= 0.98


@pytest.mark.parametrize("name,frames,seed", [("peg-in-hole-tilted", 64, 9), ("peg-in-hole", 400, 1)])
def test_hard_seeds_reach_98_percent(name, frames, seed):
    scene, demo, model = _model(name, frames, seed)
    score = score_model(scene, demo, model)
    assert score.sequence_ok and score.contact_accuracy >= 0.98, score.contact_accuracy


def test_a_short_run_between_states_that_cannot_follow_each_other_stays():
    runs = [(0, 0, 20), (1, 21, 21), (2, 22, 40)]
    assert drop_transit_runs(runs, 1) == [(0, 0, 20), (2, 21, 40)]
    assert drop_transit_runs(runs, 1, lambda a, b: {a, b} != {0, 2}) == runs
    back = [(0, 0, 20), (1, 21, 21), (0, 22, 40)]  # the same state on both sides: merged
    assert drop_transit_runs(back, 1, lambda a, b: False) == [(0, 0, 40)]


def test_a_peg_turning_flush_against_the_other_wall_keeps_that_segment():
    """Tilted peg leaving the left wall of the hole and turning flush on the right one
    (execution bench, bundled seed 189): the single frame the Viterbi gave that facet was
    dropped as a transit, and the two remaining neighbours' features never meet (the peg
    cannot be flush on the right wall and on the left corner at once): the path was
    bridged through the part and the robot refused the model."""
    from apo_execution.bench import demo_of

    scene, demo, sxy = demo_of("bundled", "peg-in-hole-tilted", 189)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, sxy))
    score = score_model(scene, demo, model)
    assert score.sequence_ok, [str(sorted(map(str, s))) for s in score.model_sequence]
    assert not any(s.infeasible for s in model.segments)
    assert all(s.transition_info.get("method") != "bridged" for s in model.segments)
