"""Every bundled demonstration generates, is continuous, penetration-free and has its intended
contact-state sequence (checked by name)."""

import numpy as np
import pytest
import shapely

from apo_contacts.contacts import Contact
from apo_contacts.features import FeatureTable
from apo_cspace.constraints import stack_constraints
from apo_cspace.synth import builtin_names, generate, load_builtin
from apo_cspace.synth.check import exact_contacts, local_exact_contacts, local_penetration, penetration


def S(*items):
    return frozenset(Contact(*c.split()) for c in items)


EXPECTED = {
    "peg-in-hole": [
        S(),
        S("ve peg/v0 left/e2"),
        S("ev peg/e3 left/v2"),
        S("ev peg/e3 left/v2", "ve peg/v1 right/e3"),
        S("ve peg/v1 right/e3"),
        S("ee peg/e1 right/e3"),
        S("ee peg/e1 right/e3", "ee peg/e0 floor/e2"),
    ],
    "peg-in-hole-tilted": [
        S(),
        S("ev peg/e0 right/v3"),
        S("ev peg/e0 right/v3", "ev peg/e3 left/v2"),
        S("ev peg/e3 left/v2", "ve peg/v1 right/e3"),
        S("ve peg/v1 right/e3"),
        S("ee peg/e1 right/e3"),
        S("ee peg/e1 right/e3", "ee peg/e0 floor/e2"),
    ],
    "ladder": [
        S(),
        S("ve rod/v0 corner/e2"),
        S("ve rod/v0 corner/e2", "ve rod/v3 corner/e3"),
        S("ve rod/v0 corner/e2"),  # pull-away and tip-over: two legs, one contact state
        S("ee rod/e3 corner/e2"),
    ],
    "corner-pivot": [S(), S("ve plate/v0 step/e2"), S("vv plate/v0 step/v2"), S("ee plate/e0 step/e1")],
    "chamfered-slot": [S(), S("ve peg/v0 block/e7"), S("ee peg/e3 block/e6"), S("ee peg/e3 block/e6", "ee peg/e0 block/e5")],
}
# contact states at the leg transitions (c-space vertices/edges where legs meet)
TRANSITIONS = {
    "corner-pivot": [S("ve plate/v0 step/e2"), S("vv plate/v0 step/v2"), S("ee plate/e0 step/e1")],
    "chamfered-slot": [S("ve peg/v0 block/e7"), S("vv peg/v0 block/v7"), S("ee peg/e3 block/e6", "ee peg/e0 block/e5")],
}


def test_builtin_names_cover_expected():
    assert set(EXPECTED) <= set(builtin_names())


@pytest.fixture(scope="module", params=sorted(EXPECTED))
def demo(request):
    scene, motion = load_builtin(request.param)
    return generate(scene, motion, np.random.default_rng(11), frames=160)


def test_segment_sequence(demo):
    assert [s.contacts for s in demo.true_segments] == EXPECTED[demo.motion.name]
    # every leg has frames at 160; consecutive legs with one contact set form one segment
    legs = [s.contacts for s in demo.legs]
    assert [c for i, c in enumerate(legs) if i == 0 or c != legs[i - 1]] == EXPECTED[demo.motion.name]
    assert sum(s.last - s.first + 1 for s in demo.true_segments) == len(demo.t)


def test_continuity_and_exact_contacts(demo):
    table = FeatureTable(demo.scene)
    for a, b in zip(demo.legs, demo.legs[1:], strict=False):
        assert np.max(np.abs(a.end - b.start)) < 1e-9
    steps = np.diff(demo.true_poses, axis=0)
    assert np.abs(steps[:, :2]).max() < 0.008 and np.abs(steps[:, 2]).max() < 0.1
    for s in demo.legs:
        if s.contacts:
            q = np.vstack([s.start, demo.true_poses[s.first : s.last + 1], s.end])
            g, _ = stack_constraints(table, s.contacts, q)
            assert np.max(np.abs(g)) < 1e-9


def test_no_penetration_by_shapely(demo):
    table = FeatureTable(demo.scene)
    fixed = [shapely.Polygon(b.polygon) for b in demo.scene.fixed]
    for wv in table.world_moving_vertices(demo.true_poses):
        part = shapely.Polygon(wv)
        assert all(part.intersection(f).area < 1e-13 for f in fixed)
    assert local_penetration(table, demo.true_poses).max() < 1e-9
    assert penetration(table, demo.true_poses).max() < 1e-9


def test_true_contacts_from_geometry(demo):
    """Both the engine's and the local exact contact finder agree with the ground truth."""
    table = FeatureTable(demo.scene)
    interior = []
    for s in demo.legs:
        for i in range(s.first, s.last + 1):
            d = [np.abs(demo.true_poses[i] - e).max() for e in (s.start, s.end)]
            if min(d) > 1e-5:  # away from transitions, where the next contact is within eps
                interior.append(i)
    assert len(interior) > 0.7 * len(demo.t)  # the final hold in a corner sits at its leg's end
    q = demo.true_poses[interior]
    truth = [demo.true_contacts[i] for i in interior]
    assert exact_contacts(table, q) == truth
    assert local_exact_contacts(table, q) == truth


def test_transition_states(demo):
    want = TRANSITIONS.get(demo.motion.name)
    if want is None:
        pytest.skip("no pinned transitions")
    table = FeatureTable(demo.scene)
    got = exact_contacts(table, np.array([s.end for s in demo.legs[:-1]]))
    assert got == want
