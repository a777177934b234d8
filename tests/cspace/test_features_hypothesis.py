"""Property tests: contacts constructed around a known pose on random polygons.

A random star-shaped (often non-convex) moving polygon is placed at a random pose q0, and
small fixed triangles are built to touch it there: a triangle edge through a moving vertex
(ve), a triangle corner on a moving edge (ev), a corner on a corner (vv), an edge flush along
a moving edge (ee). The feature of every such set must contain q0, have dimension 3 - rank,
and its analytic projection must equal the numeric one.
"""

import numpy as np
import pytest
from cspace_scenes import make_table
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from apo_contacts.contacts import Contact
from apo_contacts.errors import InputError
from apo_cspace.features import InfeasibleContactSet, feature_for
from apo_cspace.numeric import project_numeric

RANK = {"ve": 1, "ev": 1, "vv": 2, "ee": 2}
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])


def _rot(t):
    return np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])


def _ccw(tri):
    tri = np.asarray(tri)
    area = np.sum(tri[:, 0] * np.roll(tri[:, 1], -1) - np.roll(tri[:, 0], -1) * tri[:, 1])
    return tri if area > 0 else tri[::-1]


def _star(rng, n):
    gaps = rng.uniform(1.0, 2.0, n)  # every angular gap >= 2 pi / (2 n): no near-collinear vertices
    ang = rng.uniform(0, 2 * np.pi) + np.cumsum(gaps) * (2 * np.pi / gaps.sum())
    r = rng.uniform(0.6, 1.4, n)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)]) + rng.uniform(-0.3, 0.3, 2)


def _world(poly, q):
    return poly @ _rot(q[2]).T + q[:2]


def _build(rng, poly, q0, kinds):
    """Fixed triangles touching poly placed at q0; returns ({name: triangle}, [Contact])."""
    n = len(poly)
    w = _world(poly, q0)
    d = np.roll(w, -1, axis=0) - w
    d /= np.linalg.norm(d, axis=1)[:, None]
    normal = np.column_stack([d[:, 1], -d[:, 0]])  # outward, world
    cross = np.roll(d, 1, axis=0)[:, 0] * d[:, 1] - np.roll(d, 1, axis=0)[:, 1] * d[:, 0]
    convex = cross > 0
    used = rng.permutation(n)
    fixed, contacts = {}, []
    for k, kind in enumerate(kinds):
        i = int(used[k % n])
        name = f"f{k}"
        size = rng.uniform(0.15, 0.3)
        if kind in ("ve", "vv"):
            assume(convex[i])
            lam = rng.uniform(0.15, 0.85)
            m = lam * normal[i - 1] + (1 - lam) * normal[i]  # inside the vertex's normal cone
            m /= np.linalg.norm(m)
            if kind == "ve":
                e = np.array([m[1], -m[0]])  # fixed edge direction with outward normal -m
                s1, s2 = rng.uniform(0.05, 0.3, 2)
                tri = [w[i] - s1 * e, w[i] + s2 * e, w[i] + (s2 - s1) / 2 * e + size * m]
                fixed[name] = np.array(tri)
                contacts.append(Contact("ve", f"peg/v{i}", f"{name}/e0"))
            else:
                g = rng.uniform(0.2, 0.6)
                tri = [w[i], w[i] + size * _rot(-g) @ m, w[i] + size * _rot(g) @ m]
                fixed[name] = _ccw(tri)
                contacts.append(Contact("vv", f"peg/v{i}", f"{name}/v0"))
        else:
            length = np.linalg.norm(w[(i + 1) % n] - w[i])
            if kind == "ev":
                b = w[i] + rng.uniform(0.25, 0.75) * length * d[i]
                g = rng.uniform(0.3, 0.7)
                tilt = rng.uniform(-0.3, 0.3)
                tri = [b, b + size * _rot(tilt - g) @ normal[i], b + size * _rot(tilt + g) @ normal[i]]
                fixed[name] = _ccw(tri)
                contacts.append(Contact("ev", f"peg/e{i}", f"{name}/v0"))
            else:  # ee: fixed edge anti-parallel along the moving edge, overlapping part of it
                a0 = w[i] + rng.uniform(0.1, 0.5) * length * d[i]
                a1 = w[i] + rng.uniform(0.6, 1.3) * length * d[i]
                tri = [a1, a0, 0.5 * (a0 + a1) + size * normal[i]]
                fixed[name] = np.array(tri)
                contacts.append(Contact("ee", f"peg/e{i}", f"{name}/e0"))
    return fixed, contacts


KIND_SETS = [("ve",), ("ev",), ("vv",), ("ee",), ("ve", "ve"), ("ev", "ev"), ("ve", "ev"), ("ee", "ve"), ("ee", "ev"),
             ("vv", "ve"), ("vv", "ev"), ("ve", "ve", "ve"), ("ev", "ev", "ev"), ("ve", "ev", "ev"), ("ve", "ve", "ev"),
             ("ee", "vv"), ("vv", "vv"), ("ve", "ev", "ve", "ev")]  # fmt: skip


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kinds=st.sampled_from(KIND_SETS), nverts=st.integers(4, 7))
def test_constructed_feature_contains_the_pose(seed, kinds, nverts):
    rng = np.random.default_rng(seed)
    poly = _star(rng, nverts)
    q0 = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
    assume(len(kinds) <= nverts)
    fixed, contacts = _build(rng, poly, q0, kinds)
    try:
        table = make_table(poly, fixed)
    except InputError:
        assume(False)
    feat = feature_for(table, contacts)
    assert feat.dimension == 3 - min(3, sum(RANK[k] for k in kinds))
    assert np.max(np.abs(feat.residual(q0))) < 1e-9
    assert feat.validity(q0)[0] > -1e-9
    on = feat.project(q0[None])[0]
    assert np.allclose(on, q0, atol=1e-8), (feat, on, q0)
    if feat.dimension:
        u = feat.params(q0[None])
        assert np.allclose(feat.point(u)[0, :2], q0[:2], atol=1e-8)
    # Analytic projection of a perturbed pose == the numeric one.
    q = q0 + rng.normal(0, 0.01, 3)
    if feat.dimension in (1, 2) and feat.kind != "edge-class0":
        num = project_numeric(table, feat.contacts, q[None], keep_theta=True)
        assert num.converged[0]
        assert np.allclose(feat.project(q[None]), num.poses, atol=1e-9)
    elif feat.kind == "edge-class0":
        num = project_numeric(table, feat.contacts, q[None])
        assert np.allclose(feat.project(q[None]), num.poses, atol=1e-9)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), nverts=st.integers(4, 8))
def test_applicability_matches_edge_vector_test(seed, nverts):
    """ve: theta valid iff n_f . R(theta) d_k >= 0 for the body edges leaving the vertex (note 2)."""
    rng = np.random.default_rng(seed)
    poly = _star(rng, nverts)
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
    poly = _star(rng, nverts)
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
        moving = shapely.Polygon(_world(poly, q))
        disc = shapely.Point(tri[j]).buffer(0.01)
        overlap = moving.intersection(fixed).intersection(disc).area
        assert (overlap < 1e-9) == (margin > 0), (theta, margin, overlap)
