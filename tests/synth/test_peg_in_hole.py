"""The bundled peg-in-hole demonstration: segment sequence, exactness, noise."""

import math

import numpy as np
import pytest
import shapely

from apo_contacts.contacts import Contact
from apo_contacts.features import FeatureTable
from apo_cspace.constraints import stack_constraints
from apo_cspace.synth import generate, load_builtin, observations_csv, truth_json
from apo_cspace.synth.check import local_exact_contacts


def C(kind, m, f):
    return Contact(kind, m, f)


EXPECTED = [
    frozenset(),
    frozenset({C("ve", "peg/v0", "left/e2")}),
    frozenset({C("ev", "peg/e3", "left/v2")}),
    frozenset({C("ev", "peg/e3", "left/v2"), C("ve", "peg/v1", "right/e3")}),
    frozenset({C("ve", "peg/v1", "right/e3")}),
    frozenset({C("ee", "peg/e1", "right/e3")}),
    frozenset({C("ee", "peg/e1", "right/e3"), C("ee", "peg/e0", "floor/e2")}),
]


@pytest.fixture(scope="module")
def demo():
    scene, motion = load_builtin("peg-in-hole")
    return generate(scene, motion, np.random.default_rng(7))


def test_default_is_64_frames_with_paper_like_sequence(demo):
    assert len(demo.t) == 64 and demo.t[0] == 0.0
    assert np.all(np.diff(demo.t) > 0)
    assert [s.contacts for s in demo.true_segments] == EXPECTED
    # segments tile the frames in time order
    assert demo.true_segments[0].first == 0 and demo.true_segments[-1].last == 63
    for a, b in zip(demo.true_segments, demo.true_segments[1:], strict=False):
        assert b.first == a.last + 1
    # final pose: peg seated in the hole's bottom right corner (flush on floor and wall)
    np.testing.assert_allclose(demo.true_poses[-1], [0.0005, -0.05, 0.0], atol=1e-12)


def test_legs_are_continuous_and_contacts_hold(demo):
    table = FeatureTable(demo.scene)
    for a, b in zip(demo.legs, demo.legs[1:], strict=False):
        assert np.max(np.abs(a.end - b.start)) < 1e-9
    for s in demo.true_segments:
        if s.contacts:
            g, _ = stack_constraints(table, s.contacts, demo.true_poses[s.first : s.last + 1])
            assert np.max(np.abs(g)) < 1e-9
            g, _ = stack_constraints(table, s.contacts, np.vstack([s.start, s.end]))
            assert np.max(np.abs(g)) < 1e-9
        for i in range(s.first, s.last + 1):
            assert demo.true_contacts[i] == s.contacts
            assert demo.at_transition[i] == (i > 0 and abs(demo.t[i] - s.t_start) < 1e-12)


def test_dense_path_is_smooth_penetration_free_and_exact():
    scene, motion = load_builtin("peg-in-hole")
    d = generate(scene, motion, 0, frames=400)
    table = FeatureTable(scene)
    steps = np.abs(np.diff(d.true_poses, axis=0))
    assert steps[:, :2].max() < 0.002 and steps[:, 2].max() < 0.01  # no jumps
    fixed = [shapely.Polygon(b.polygon) for b in scene.fixed]
    wv = table.world_moving_vertices(d.true_poses)
    for i in range(0, len(d.t), 3):
        peg = shapely.Polygon(wv[i])
        for f in fixed:
            assert peg.intersection(f).area < 1e-13  # 1e-9 m sliver along 0.16 m of boundary
    exact = local_exact_contacts(table, d.true_poses)
    agree = [exact[i] == d.true_contacts[i] for i in range(len(d.t))]
    assert np.mean(agree) > 0.97  # only frames within 1e-7 m of a transition may differ


def test_noise_statistics_and_reproducibility():
    scene, motion = load_builtin("peg-in-hole")
    sx, st = 0.001, math.radians(0.5)
    a = generate(scene, motion, 3, sigma_xy=sx, sigma_theta=st, frames=400)
    b = generate(scene, motion, 3, sigma_xy=sx, sigma_theta=st, frames=400)
    np.testing.assert_array_equal(a.observed, b.observed)
    err = a.observed - a.true_poses
    assert abs(err[:, :2].std() / sx - 1) < 0.1
    assert abs(err[:, 2].std() / st - 1) < 0.15
    assert np.abs(err.mean(axis=0) / [sx, sx, st]).max() < 0.2
    c = generate(scene, motion, 4, sigma_xy=sx, sigma_theta=st, frames=400)
    assert not np.allclose(c.observed, a.observed)
    np.testing.assert_array_equal(c.true_poses, a.true_poses)


def test_outliers_are_flagged_and_larger():
    scene, motion = load_builtin("peg-in-hole")
    d = generate(scene, motion, 5, frames=400, outliers=0.05)
    assert d.outlier.sum() == 20
    err = np.hypot(*(d.observed - d.true_poses)[:, :2].T)
    assert np.median(err[d.outlier]) > 4 * np.median(err[~d.outlier])


def test_rate_sampling():
    scene, motion = load_builtin("peg-in-hole")
    d = generate(scene, motion, 1, rate=50.0)
    assert len(d.t) == 411 and d.t[-1] == pytest.approx(8.2)
    np.testing.assert_allclose(np.diff(d.t), 0.02)


def test_writers(demo):
    text = observations_csv(demo)
    lines = text.splitlines()
    assert lines[0].startswith("t,x,y,theta")
    assert len(lines) == 65
    row = [float(v) for v in lines[5].split(",")[:4]]
    np.testing.assert_allclose(row, [demo.t[4], *demo.observed[4]], atol=1e-9)
    truth = truth_json(demo)
    assert len(truth["frames"]) == 64 and len(truth["segments"]) == 7
    assert truth["segments"][3]["contacts"] == [
        {"kind": "ev", "moving": "peg/e3", "fixed": "left/v2"},
        {"kind": "ve", "moving": "peg/v1", "fixed": "right/e3"},
    ]


def test_extra_vertices_keep_the_demonstration():
    """The cost-scaling variant (apo bench model --extra-vertices): more fixed vertices, far
    from contact, and the same true contact sequence."""
    from apo_cspace.synth import peg_in_hole_with_extra_vertices

    scene, motion = peg_in_hole_with_extra_vertices(15)
    assert sum(len(b.polygon) for b in scene.fixed) == 12 + 15
    demo = generate(scene, motion, np.random.default_rng(0), sigma_xy=0.0005, sigma_theta=math.radians(0.3), frames=64)
    seq = [s.contacts for s in demo.true_segments]
    assert seq == EXPECTED
    for body in scene.fixed:
        assert shapely.Polygon(body.polygon).is_valid
