"""Per feature class on the note's scenes: round trips, zero residual, analytic == numeric projection."""

import numpy as np
import pytest

from apo_contacts.contacts import Contact as C
from apo_cspace.features import feature_for
from apo_cspace.numeric import project_numeric

# (fixture, contacts, kind, parameter box (lo, hi) per parameter, numeric projection keeps theta)
CASES = [
    ("chamfer", [C("ve", "peg/v0", "left/e2")], "facet-ve", [(0.0, 0.7), (-0.7, 0.7)], True),
    ("hole", [C("ev", "peg/e3", "left/v2")], "facet-ev", [(0.0, 4.0), (0.05, 1.5)], True),
    ("ladder", [C("ve", "peg/v0", "l/e2"), C("ve", "peg/v3", "l/e3")], "edge-class1", [(0.05, 1.5)], True),
    ("hole", [C("ev", "peg/e0", "right/v3"), C("ev", "peg/e3", "left/v2")], "edge-class2", [(0.6, 1.55)], True),
    ("hole", [C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2")], "edge-class3", [(0.11, 0.58)], True),
    ("hole", [C("vv", "peg/v0", "left/v2")], "edge-vv", [(-1.4, 1.4)], True),
    ("hole", [C("ee", "peg/e0", "right/e2")], "edge-class0", [(0.0, 10.8)], False),
    ("hole", [C("ve", "peg/v3", "left/e1"), C("ve", "peg/v1", "right/e3")], "edge-parallel", [(3.8, 5.0)], False),
]
IDS = [c[2] for c in CASES]


def _setup(request, case, n=25, seed=0):
    name, contacts, kind, box, keep = case
    table = request.getfixturevalue(name)
    feat = feature_for(table, contacts)
    rng = np.random.default_rng(seed)
    lo, hi = np.array(box).T
    u = rng.uniform(lo, hi, (n, len(box)))
    return table, feat, u, keep, rng


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_forward_inverse_round_trip(request, case):
    table, feat, u, _, _ = _setup(request, case)
    assert feat.kind == case[2] and feat.n_params == len(case[3]) == feat.dimension
    q = feat.point(u)
    assert q.shape == (len(u), 3)
    assert np.max(np.abs(feat.residual(q))) < 1e-12
    assert np.allclose(feat.params(q), u, atol=1e-12)
    assert np.allclose(feat.project(q), q, atol=1e-12)
    assert np.all(feat.validity(u) >= 0) and np.allclose(feat.validity(u), feat.validity(q))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_analytic_projection_equals_numeric(request, case):
    table, feat, u, keep, rng = _setup(request, case)
    q = feat.point(u) + rng.normal(0, 0.02, (len(u), 3))
    proj = feat.project(q)
    assert np.allclose(feat.project(proj), proj, atol=1e-12)  # idempotent
    num = project_numeric(table, feat.contacts, q, keep_theta=keep)
    assert np.all(num.converged)
    assert np.max(np.abs(proj - num.poses)) < 1e-9
    if keep:
        assert np.array_equal(proj[:, 2], q[:, 2])


def test_single_pose_and_vector_inputs_agree(hole):
    feat = feature_for(hole, CASES[4][1])
    q = feat.point(np.array([[0.2], [0.3]]))
    assert np.allclose(feat.project(q[0]), q[:1])
    assert feat.validity(q[0]).shape == (1,)


def test_ev_facet_validity_edges(hole):
    """e3 on b1: theta in [0, pi/2] and p in [0, 4]."""
    f = feature_for(hole, [C("ev", "peg/e3", "left/v2")])
    eps = 1e-4
    u = np.array([[2, eps], [2, -eps], [2, np.pi / 2 - eps], [2, np.pi / 2 + eps], [eps, 1], [-eps, 1], [4 - eps, 1], [4 + eps, 1]])
    m = f.validity(u)
    assert np.all(m[0::2] > 0) and np.all(m[1::2] < 0)
    assert m[0] == pytest.approx(eps * hole.m_radius, rel=1e-6)  # angle margins are rho * angle


def test_vv_validity_range(hole):
    """BL on b1: the wedges [theta, theta + pi/2] and [pi, 3 pi/2] are disjoint for theta in [-pi/2, pi/2]."""
    f = feature_for(hole, [C("vv", "peg/v0", "left/v2")])
    eps = 1e-4
    m = f.validity(np.array([[-np.pi / 2 + eps], [-np.pi / 2 - eps], [np.pi / 2 - eps], [np.pi / 2 + eps]]))
    assert m[0] > 0 > m[1] and m[2] > 0 > m[3]


def test_class3_pole_is_finite_and_invalid(hole):
    """Moving edge parallel to the fixed edge (theta = 0): D = 0, the edge runs off to infinity."""
    f = feature_for(hole, CASES[4][1])
    q = f.point(np.array([[0.0], [1e-14], [-1e-14]]))
    assert np.all(np.isfinite(q))
    assert np.all(f.validity(q) < 0)
    assert np.all(np.abs(f.determinant([0.0, 1e-14])) < 1e-13)


def test_class0_theta_branch_and_full_metric(hole):
    f = feature_for(hole, [C("ee", "peg/e0", "right/e2")])
    q = np.array([[5.0, 2.1, 0.05 + 4 * np.pi]])
    proj = f.project(q)
    assert proj[0, 2] == pytest.approx(4 * np.pi)
    num = project_numeric(hole, f.contacts, q)
    assert np.allclose(proj, num.poses, atol=1e-9)


def test_valid_intervals_of_edges(hole):
    t3 = feature_for(hole, CASES[4][1])
    (lo, hi), = t3.valid_intervals()
    assert lo == pytest.approx(0.102822, abs=1e-6) and hi == pytest.approx(0.585686, abs=1e-6)
    assert t3.validity([[lo + 1e-9]])[0] >= 0 > t3.validity([[lo - 1e-6]])[0]
    (lo, hi), = feature_for(hole, CASES[6][1]).valid_intervals()
    assert (lo, hi) == pytest.approx((0.0, 10.8))
    wedge = feature_for(hole, CASES[7][1])
    (lo, hi), = wedge.valid_intervals()
    assert wedge.point([[lo]])[0, 1] == pytest.approx(-1.886796, abs=1e-6)  # starts at T3's lower end
    assert wedge.validity([[lo + 1e-9], [hi - 1e-9]]).min() >= 0 > wedge.validity([[hi + 1e-6]])[0]


def test_valid_interval_wrapping_through_pi():
    """BL on b1 is valid for theta in [-pi/2, pi/2]; in a world turned by pi that is [pi/2, 3 pi/2]."""
    from cspace_scenes import LEFT, PEG, RIGHT, make_table

    turn = lambda poly: (-np.asarray(poly, dtype=float)).tolist()  # noqa: E731  (rotation by pi)
    table = make_table(PEG, {"left": turn(LEFT), "right": turn(RIGHT)})
    (lo, hi), = feature_for(table, [C("vv", "peg/v0", "left/v2")]).valid_intervals()
    assert lo == pytest.approx(np.pi / 2, abs=1e-9) and hi == pytest.approx(3 * np.pi / 2, abs=1e-9)
