"""feature_for over whole contact sets: dimension = 3 - rank, degenerate, dependent and infeasible sets, cache."""

import numpy as np
import pytest
from cspace_scenes import PEG, build_contacts, make_table, star_polygon

from apo_contacts.contacts import Contact as C
from apo_contacts.contacts import reduce_contacts
from apo_cspace.features import FeatureCache, FreeSpace, InfeasibleContactSet, feature_for, nearest_branch
from apo_cspace.intersect import transition_point
from apo_cspace.numeric import project_numeric


def test_free_space_is_identity(hole):
    f = feature_for(hole, [])
    assert isinstance(f, FreeSpace) and f.dimension == 3 and f.kind == "free"
    q = np.array([[0.1, 2.0, 7.0], [3.0, -1.0, 0.0]])
    assert np.array_equal(f.project(q), q) and np.array_equal(f.point(f.params(q)), q)
    assert f.residual(q).shape == (2, 0) and np.all(np.isinf(f.validity(q)))


@pytest.mark.parametrize(
    "contacts, match",
    [
        ([C("ve", "peg/v9", "left/e1")], "unknown feature"),
        ([C("ve", "peg/e0", "left/e1")], "needs a moving mv"),
        ([C("xx", "peg/v0", "left/e1")], "unknown contact kind"),
        ([C("ee", "peg/e0", "right/e2"), C("ee", "peg/e3", "right/e3")], "needs theta"),
        ([C("ee", "peg/e0", "right/e2"), C("ve", "peg/v2", "right/e2")], "contradictory"),
        # four generic rows: the third fixes theta on the edge, the fourth fails there
        ([C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2"), C("ev", "peg/e0", "right/v3"), C("vv", "peg/v2", "left/v2")],
         "overdetermined|contradictory"),
        ([C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2"), C("ve", "peg/v2", "right/e2")], "validity"),
    ],
)
def test_infeasible_sets_raise_clearly(hole, contacts, match):
    with pytest.raises(InfeasibleContactSet, match=match):
        feature_for(hole, contacts)


def test_reflex_features_cannot_touch(ladder):
    # l/v3 = (0, 0) is the L-shape's reflex corner
    with pytest.raises(InfeasibleContactSet, match="reflex"):
        feature_for(ladder, [C("ev", "peg/e0", "l/v3")])
    notched = make_table([[-1, -2], [1, -2], [1, 2], [0, 1], [-1, 2]], {"t": [[5, 5], [6, 5], [6, 6]]})
    with pytest.raises(InfeasibleContactSet, match="reflex"):
        feature_for(notched, [C("ve", "peg/v3", "t/e0")])


def test_two_vertices_on_one_line_fix_theta(ladder):
    """BL and BR on the floor (parallel rows): theta* = 0 (the upside-down root is inapplicable)."""
    f = feature_for(ladder, [C("ve", "peg/v0", "l/e2"), C("ve", "peg/v1", "l/e2")])
    assert f.kind == "edge-parallel" and f.theta == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(f.point([[5.0]]), [[6.0, 2.0, 0.0]])  # anchor BL at p = 5 from (10, 0): x_BL = 5
    v = feature_for(ladder, [C("ve", "peg/v0", "l/e2"), C("ve", "peg/v1", "l/e2"), C("ve", "peg/v3", "l/e3")])
    assert v.kind == "vertex" and np.allclose(v.q, [1.0, 2.0, 0.0], atol=1e-12)


def _ladder_with(block):
    return make_table(PEG, {"l": [[-1, -1], [10, -1], [10, 0], [0, 0], [0, 10], [-1, 10]], "c": block})


LADDER_TR = [C("ve", "peg/v0", "l/e2"), C("ve", "peg/v3", "l/e3"), C("ve", "peg/v2", "c/e0")]


def _ladder(theta):
    return np.array([np.cos(theta) + 2 * np.sin(theta), np.sin(theta) + 2 * np.cos(theta), theta])


def test_ladder_vertex_with_a_parallel_pair():
    """TR under a horizontal edge y = 2.5 is parallel to BL on the floor: theta* from 2 sin + 4 cos = 2.5."""
    v = feature_for(_ladder_with([[0.05, 2.5], [0.6, 2.5], [0.3, 3.5]]), LADDER_TR)
    theta = np.arctan2(2, 4) + np.arccos(2.5 / np.sqrt(20))  # the other root (theta < 0) is inapplicable
    assert v.dimension == 0 and np.allclose(v.q, _ladder(theta), atol=1e-12)
    assert v.validity(v.q)[0] > 0


def test_ladder_vertex_by_root_finding():
    """TR on a sloped edge: theta solved along the class-1 ladder edge by bracketed root finding."""
    p0, p1 = np.array([0.05, 2.4]), np.array([0.6, 2.6])
    v = feature_for(_ladder_with([p0, p1, [0.3, 3.5]]), LADDER_TR)
    th = np.linspace(0, np.pi / 2, 200001)
    tr = np.column_stack([2 * np.cos(th), 2 * np.sin(th) + 4 * np.cos(th)]) - p0
    side = tr[:, 0] * (p1 - p0)[1] - tr[:, 1] * (p1 - p0)[0]
    k = np.flatnonzero(np.diff(np.sign(side)))[0]
    assert v.dimension == 0 and np.allclose(v.q, _ladder(th[k]), atol=1e-4)
    assert np.max(np.abs(v.residual(v.candidates))) < 1e-9
    assert v.validity(v.q)[0] > 0


def test_dependent_rows_keep_the_dimension(hole):
    vv = C("vv", "peg/v0", "left/v2")
    implied = C("ve", "peg/v0", "left/e1")  # incident to left/v2: implied by the vv
    assert reduce_contacts([vv, implied], hole) == frozenset([vv])
    f = feature_for(hole, [vv, implied])
    assert f.dimension == 1 and f.kind == "edge-vv"
    assert np.allclose(f.point([[0.3]]), feature_for(hole, [vv]).point([[0.3]]))
    ee = C("ee", "peg/e0", "right/e2")
    g = feature_for(hole, [ee, C("ve", "peg/v1", "right/e2")])  # unreduced: the edge's end vertex
    assert g.kind == "edge-class0" and g.dimension == 1


def test_tight_hole_two_flush_sides_is_a_line():
    """Hole exactly the peg's width: both sides flush (two parallel ee) is a line, not a vertex."""
    left = [[-10, -5], [-1, -5], [-1, 0], [-10, 0]]
    right = [[1, -5], [10, -5], [10, 0], [1, 0]]
    table = make_table(PEG, {"left": left, "right": right})
    f = feature_for(table, [C("ee", "peg/e3", "left/e1"), C("ee", "peg/e1", "right/e3")])
    assert f.kind == "edge-class0" and f.dimension == 1
    q = f.point(np.linspace(1, 4, 4)[:, None])
    assert np.allclose(q[:, [0, 2]], 0.0, atol=1e-12) and np.max(np.abs(f.residual(q))) < 1e-12


def test_ee_plus_wall_contact_is_a_vertex(hole):
    v = feature_for(hole, [C("ee", "peg/e0", "right/e2"), C("vv", "peg/v0", "right/v3")])
    assert v.kind == "vertex" and np.allclose(v.q, [2.2, 2.0, 0.0])


def test_vertex_projection_picks_the_nearest_root_on_the_pose_branch(hole):
    v = feature_for(hole, [C("ev", "peg/e3", "left/v2"), C("vv", "peg/v1", "right/v3")])
    assert len(v.candidates) >= 1
    q = v.q + np.array([0.01, -0.01, 2 * np.pi + 0.01])
    assert np.allclose(v.project(q[None])[0], v.q + [0, 0, 2 * np.pi])
    assert np.array_equal(v.point(np.zeros((3, 0))), np.repeat(v.q[None], 3, axis=0))


def test_cache_returns_one_object_and_reraises(hole):
    cache = FeatureCache(hole)
    a = cache.get([C("vv", "peg/v0", "left/v2")])
    assert cache.get(frozenset([C("vv", "peg/v0", "left/v2")])) is a
    bad = [C("ev", "peg/e3", "left/v2"), C("ev", "peg/e1", "right/v3")]
    for _ in range(2):
        with pytest.raises(InfeasibleContactSet):
            cache.get(bad)
    assert len(cache) == 2


def _vertex_edge_contacts(table):
    """Every ve and ev contact of a table's parts."""
    mv, fv, me, fe = table.mv_names, table.fv_names, table.me_names, table.fe_names
    return [C("ve", v, e) for v in mv for e in fe] + [C("ev", e, v) for e in me for v in fv]


def test_a_set_with_an_infeasible_subset_is_infeasible(hole):
    """The cache's shortcut (a subset without configurations rules out its supersets) holds
    for feature_for itself on random three-contact sets of the hole."""
    rng = np.random.default_rng(3)
    contacts = _vertex_edge_contacts(hole)
    checked = 0
    for _ in range(400):
        trio = [contacts[k] for k in rng.choice(len(contacts), 3, replace=False)]
        if len(reduce_contacts(trio, hole)) != 3:
            continue
        pairs = [trio[:2], trio[1:], [trio[0], trio[2]]]
        if not any(_infeasible(hole, p) for p in pairs):
            continue
        checked += 1
        assert _infeasible(hole, trio), trio
        cache = FeatureCache(hole)
        for p in pairs:
            _infeasible(cache, p)  # the cache learns which pairs are infeasible
        with pytest.raises(InfeasibleContactSet, match="without"):
            cache.get(trio)
    assert checked > 50, checked


def _infeasible(table_or_cache, contacts):
    get = table_or_cache.get if isinstance(table_or_cache, FeatureCache) else lambda cs: feature_for(table_or_cache, cs)
    try:
        get(contacts)
    except InfeasibleContactSet:
        return True
    return False


def test_two_applicable_wedge_branches():
    """A wedge between anti-parallel walls whose two theta* are both applicable (random polygon, seed 14)."""
    rng = np.random.default_rng(14)
    poly = star_polygon(rng, 6)
    q0 = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
    fixed, contacts = build_contacts(rng, poly, q0, ("ve", "vw"))
    table = make_table(poly, fixed)
    feat = feature_for(table, contacts)
    assert feat.kind == "edge-parallel" and len(feat.alternatives) == 1
    other = feat.alternatives[0]
    assert other.contacts == feat.contacts and other.theta != pytest.approx(feat.theta)
    on = nearest_branch(feat, q0[None])
    assert on.theta == pytest.approx(q0[2]) and np.allclose(on.project(q0[None]), q0[None])
    assert FeatureCache(table).get(contacts, near=q0[None]).theta == pytest.approx(q0[2])
    facet = feature_for(table, contacts[:1])
    q, info = transition_point(table, facet, feat, q0[None], q0[None])
    assert np.allclose(q, q0) and info["residual_b"] < 1e-12


def test_parallel_peg_sides_on_two_pins():
    """ev+ev with parallel moving edges made real by pins: 2.4 cos + 0.5 sin = 2 (peg width) fixes theta*."""
    left_pin = [[-1.2, 0.0], [-2.2, 0.1], [-2.2, -0.1]]  # apex b1 = (-1.2, 0) pointing +x
    right_pin = [[1.2, 0.5], [2.2, 0.4], [2.2, 0.6]]  # apex b2 = (1.2, 0.5) pointing -x
    table = make_table(PEG, {"lp": left_pin, "rp": right_pin})
    contacts = [C("ev", "peg/e3", "lp/v0"), C("ev", "peg/e1", "rp/v0")]
    feat = feature_for(table, contacts)
    assert feat.kind == "edge-parallel"
    phi, delta = np.arctan2(0.5, 2.4), np.arccos(2 / np.hypot(2.4, 0.5))
    thetas = sorted([feat.theta] + [a.theta for a in feat.alternatives])
    assert np.allclose(thetas, sorted([phi - delta, phi + delta]), atol=1e-12)
    for branch in (feat, *feat.alternatives):
        p = np.linspace(0, 4, 41)[:, None]
        ok = branch.validity(p) > 0  # both contact points inside their sides
        assert 5 < ok.sum() < 41
        q = branch.point(p[ok])
        assert np.max(np.abs(branch.residual(q))) < 1e-12
        noisy = q + np.random.default_rng(0).normal(0, 0.01, q.shape)
        assert np.allclose(branch.project(noisy), project_numeric(table, branch.contacts, noisy).poses, atol=1e-9)
