"""Property tests: contacts constructed around a known pose on random polygons.

A random star-shaped (often non-convex) moving polygon is placed at a random pose q0, and
small fixed triangles are built to touch it there: a triangle edge through a moving vertex
(ve), a triangle corner on a moving edge (ev), a corner on a corner (vv), an edge flush along
a moving edge (ee). The feature of every such set must contain q0, have dimension 3 - rank,
and its analytic projection must equal the numeric one.
"""

import numpy as np
import pytest
from cspace_scenes import build_contacts, make_table, star_polygon, world_polygon
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from apo_contacts.contacts import Contact
from apo_contacts.errors import InputError
from apo_cspace.features import InfeasibleContactSet, ThetaEdge, feature_for, nearest_branch
from apo_cspace.numeric import project_numeric

RANK = {"ve": 1, "vw": 1, "ev": 1, "vv": 2, "ee": 2}
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])


KIND_SETS = [("ve",), ("ev",), ("vv",), ("ee",), ("ve", "ve"), ("ev", "ev"), ("ve", "ev"), ("ee", "ve"), ("ee", "ev"),
             ("vv", "ve"), ("vv", "ev"), ("ve", "ve", "ve"), ("ev", "ev", "ev"), ("ve", "ev", "ev"), ("ve", "ve", "ev"),
             ("ee", "vv"), ("vv", "vv"), ("ve", "ev", "ve", "ev"), ("ve", "vw"), ("ve", "vw", "ev"),
             ("ve", "vw", "ve")]  # fmt: skip


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kinds=st.sampled_from(KIND_SETS), nverts=st.integers(4, 7))
@example(seed=16912842, kinds=("ve", "vw"), nverts=4)  # two theta* 0.005 rad apart: numeric lands on the other
def test_constructed_feature_contains_the_pose(seed, kinds, nverts):
    rng = np.random.default_rng(seed)
    poly = star_polygon(rng, nverts)
    q0 = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
    assume(len(kinds) <= nverts)
    fixed, contacts = build_contacts(rng, poly, q0, kinds)
    try:
        table = make_table(poly, fixed)
    except InputError:
        assume(False)
    every = feature_for(table, contacts)
    feat = nearest_branch(every, q0[None])
    assert feat.dimension == 3 - min(3, sum(RANK[k] for k in kinds))
    assert np.max(np.abs(feat.residual(q0))) < 1e-9
    assert feat.validity(q0)[0] > -1e-9
    on = feat.project(q0[None])[0]
    assert np.allclose(on, q0, atol=1e-8), (feat, on, q0)
    if feat.dimension:
        u = feat.params(q0[None])
        assert np.allclose(feat.point(u)[0, :2], q0[:2], atol=1e-8)
    if feat.dimension == 1:  # q0 is valid, so its parameter lies in a valid interval
        x = u[0, 0]
        if isinstance(feat, ThetaEdge):
            x = (x + np.pi) % (2 * np.pi) - np.pi
            inside = [lo - 1e-9 <= x + k * 2 * np.pi <= hi + 1e-9 for lo, hi in feat.valid_intervals() for k in (0, 1)]
        else:
            inside = [lo - 1e-9 <= x <= hi + 1e-9 for lo, hi in feat.valid_intervals()]
        assert any(inside), (feat, x, feat.valid_intervals())
    # Analytic projection of a perturbed pose == the numeric one.
    q = q0 + rng.normal(0, 0.01, 3)
    if feat.dimension in (1, 2) and feat.kind not in ("edge-class0", "edge-parallel"):
        num = project_numeric(table, feat.contacts, q[None], keep_theta=True)
        assert num.converged[0]
        assert np.allclose(feat.project(q[None]), num.poses, atol=1e-9)
    elif feat.dimension == 1:  # theta fixed by the set: the in-slice projection is the metric-nearest point
        num = project_numeric(table, feat.contacts, q[None])
        # Gauss-Newton from the perturbed pose may settle on another applicable branch (theta*)
        branches = [every, *getattr(every, "alternatives", ())]
        assert any(np.allclose(b.project(q[None]), num.poses, atol=1e-9) for b in branches), (branches, num.poses)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), nverts=st.integers(4, 8))
def test_applicability_matches_edge_vector_test(seed, nverts):
    """ve: theta valid iff n_f . R(theta) d_k >= 0 for the body edges leaving the vertex (note 2)."""
    rng = np.random.default_rng(seed)
    poly = star_polygon(rng, nverts)
    tri = np.array([[3.0, 0.0], [5.0, 0.5], [4.0, 2.0]])
    table = make_table(poly, {"t": tri})
    theta = rng.uniform(-np.pi, np.pi, 200)
    for i in range(nverts):
        for j in range(3):
            c = Contact("ve", f"peg/v{i}", f"t/e{j}")
            if not table.m_convex[i]:
                with pytest.raises(InfeasibleContactSet, match="reflex"):
                    feature_for(table, [c])
                continue
            f = feature_for(table, [c])
            legs = np.array([poly[(i + 1) % nverts] - poly[i], poly[i - 1] - poly[i]])
            rot = np.stack([np.cos(theta), -np.sin(theta), np.sin(theta), np.cos(theta)], axis=1).reshape(-1, 2, 2)
            test = np.einsum("k,nkl,ml->nm", table.f_normal[j], rot, legs)
            inside = np.all(test >= 0, axis=1)
            margin = f.angle_margin(theta)
            clear = np.abs(margin) > 1e-9
            assert np.array_equal(inside[clear], margin[clear] > 0)
        for j in range(3):  # ev: n(theta + alpha_m) . w_k >= 0 for the fixed edges leaving b
            f = feature_for(table, [Contact("ev", f"peg/e{i}", f"t/v{j}")])
            legs = np.array([tri[(j + 1) % 3] - tri[j], tri[j - 1] - tri[j]])
            ang = theta + table.m_alpha[i]
            n = np.column_stack([np.sin(ang), -np.cos(ang)])
            inside = np.all(n @ legs.T >= 0, axis=1)
            margin = f.angle_margin(theta)
            clear = np.abs(margin) > 1e-9
            assert np.array_equal(inside[clear], margin[clear] > 0)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), nverts=st.integers(4, 8))
def test_vv_applicability_is_wedge_disjointness(seed, nverts):
    """vv: theta valid iff the two vertex wedges do not overlap (checked with small discs)."""
    shapely = pytest.importorskip("shapely")
    rng = np.random.default_rng(seed)
    poly = star_polygon(rng, nverts)
    tri = np.array([[3.0, 0.0], [5.0, 0.5], [4.0, 2.0]])
    table = make_table(poly, {"t": tri})
    i, j = int(rng.integers(nverts)), int(rng.integers(3))
    try:
        f = feature_for(table, [Contact("vv", f"peg/v{i}", f"t/v{j}")])
    except InfeasibleContactSet:
        return
    fixed = shapely.Polygon(tri)
    for theta in rng.uniform(-np.pi, np.pi, 40):
        margin = f.angle_margin([theta])[0]
        if abs(margin) < 0.05:
            continue
        q = f.point([[theta]])[0]
        moving = shapely.Polygon(world_polygon(poly, q))
        disc = shapely.Point(tri[j]).buffer(0.01)
        overlap = moving.intersection(fixed).intersection(disc).area
        assert (overlap < 1e-9) == (margin > 0), (theta, margin, overlap)
