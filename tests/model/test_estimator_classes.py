"""The contact-state estimator (estimator.py, ``--estimator hmm``) on issue 10's five classes,
hand-written exact motions with noise (handmade.py): free motion in a tight clearance, guarded
approaches, leaving a wall while seated, rotating out of flush, a clearance below the noise.
The default per-frame selection fails the first three (labels the slot wall, starts the floor
contact early, keeps the wall to the end)."""


import handmade as H
import numpy as np
import pytest

from apo_contacts.contacts import Contact
from apo_cspace.model import ModelParams, build_model

SIGMA = 0.0002
FLOOR = frozenset({Contact("ee", "peg/e0", "floor/e2")})
RIGHT = Contact("ee", "peg/e1", "right/e3")
LEFT = Contact("ee", "peg/e3", "left/e1")


def model_of(scene, poses, seed, sigma=SIGMA, estimator="hmm"):
    t, obs, truth = H.demo(scene, poses, sigma, seed)
    model = build_model(scene, t, obs, ModelParams.for_scene(scene, sigma, estimator=estimator))
    labels = [model.segments[k].state for k in model.labels]
    return model, labels, truth


def first_contact(sets):
    return next(i for i, s in enumerate(sets) if s)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_free_motion_inside_a_tight_clearance_stays_free(seed):
    """Class 1: 0.4 mm (2 sigma) from both walls for 68 frames: no wall contact."""
    model, labels, truth = model_of(H.scene(0.0004, SIGMA), H.free_in_clearance(), seed)
    assert all(not s for s in truth)
    assert sum(1 for s in labels if s) <= 3
    free = [i for i, s in enumerate(labels) if not s]
    # the corrected poses are not pulled onto a wall: they stay about 0.4 mm off both
    assert np.mean(np.abs(model.corrected[free, 0]) < 0.0002) >= 0.9


@pytest.mark.parametrize("frames,early", [(64, 2), (400, 16)])
def test_guarded_approach_starts_the_contact_where_the_part_reaches_the_surface(frames, early):
    """Class 2: the last 2 mm taken slowly; the contact starts where the floor is reached, not
    where it comes within tolerance (the per-frame selection starts it 3 frames early at 64)."""
    for seed in range(3):
        model, labels, truth = model_of(H.scene(0.001, SIGMA), H.guarded_approach(frames), seed)
        assert [s.state for s in model.segments] == [frozenset(), FLOOR]
        assert abs(first_contact(labels) - first_contact(truth)) <= early


@pytest.mark.parametrize("frames,last", [(64, 6), (400, 36)])
def test_leaving_a_wall_while_seated_drops_it_and_invents_no_other(frames, last):
    """Class 3: seated against the right wall, 0.7 mm away from it for the last frames (0.3 mm
    from the left wall): the right wall is lost, the left one never made."""
    for seed in range(3):
        model, labels, truth = model_of(H.scene(0.0005, SIGMA), H.leave_wall(frames, last=last), seed)
        assert [s.state for s in model.segments] == [FLOOR | {RIGHT}, FLOOR]
        assert all(LEFT not in s for s in labels)
        assert labels[-1] == truth[-1] == FLOOR


def test_rotating_out_of_flush_for_three_frames_is_its_own_state():
    """Class 4: the edge turns 1.8 deg off the floor about a corner for 3 frames: the corner
    contact between two flush runs, and theta follows (not held at the flush angle)."""
    hits = turned = 0
    for seed in range(3):
        poses = H.rotate_out(64)
        model, labels, truth = model_of(H.scene(0.002, SIGMA), poses, seed)
        tilted = [i for i, s in enumerate(truth) if s != FLOOR]
        hits += sum(labels[i] == truth[i] for i in tilted)
        turned += int(np.sum(np.abs(model.corrected[tilted, 2] - poses[tilted, 2]) < np.radians(0.6)))
    assert hits >= 7 and turned >= 6  # of 9 frames (the per-frame selection: theta held at 0)


def test_which_wall_in_a_clearance_below_the_noise_is_a_probability():
    """Class 5: sliding down flush on the right wall, 0.3 mm from the left one, at 0.5 mm of
    noise: where 24 frames cannot decide (their mean is nearer the wrong wall), the model says
    so: the frames it gets wrong are given clearly lower probabilities than those it gets right."""
    sigma = 0.0005
    p_state, right = [], []
    for seed in range(40):
        model, labels, truth = model_of(H.scene(0.00015, sigma), H.slide_on_wall(24), seed, sigma)
        p_state += list(model.p_state)
        right += [a == b for a, b in zip(labels, truth, strict=True)]
        for o in model.to_json()["observations"]:
            assert 0.0 <= o["p_state"] <= 1.0
            assert sum(a["p"] for a in o["alternatives"]) <= 1.0 - o["p_state"] + 1e-6
    p_state, right = np.array(p_state), np.array(right, dtype=bool)
    assert 0 < right.sum() < len(right)
    assert p_state[~right].mean() < p_state[right].mean() - 0.1
    assert p_state[~right].mean() < 0.75
