"""Property tests of transition points on contacts constructed around a known pose (random polygons)."""

import numpy as np
from cspace_scenes import build_contacts, make_table, star_polygon
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from apo_contacts.errors import InputError
from apo_cspace.features import ThetaEdge, feature_for
from apo_cspace.intersect import alternating_projection, transition_point

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
# (kinds built at q0, contacts of segment a, contacts of segment b) as index lists
SPLITS = [
    (("ve", "ev"), [0], [1]),  # facet -> facet: their common edge
    (("ev", "ev"), [0], [0, 1]),  # facet -> edge
    (("ve", "ve"), [0, 1], [1]),  # edge -> facet (a contact lost)
    (("ve", "ev", "ev"), [0, 1], [0, 1, 2]),  # edge -> vertex
    (("ve", "ev", "ve"), [0, 1], [1, 2]),  # edge -> edge sharing a contact: the vertex of all three
    (("vv", "ev"), [0], [0, 1]),  # vv circle -> vertex
    (("ee", "ve"), [0], [0, 1]),  # class 0 -> vertex
    (("ee",), [], [0]),  # free -> class 0
    (("ve",), [0], []),  # facet -> free
]


def _scene(seed, kinds):
    rng = np.random.default_rng(seed)
    poly = star_polygon(rng, 6)
    q0 = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
    fixed, contacts = build_contacts(rng, poly, q0, kinds)
    try:
        table = make_table(poly, fixed)
    except InputError:
        assume(False)
    return rng, table, q0, contacts


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), split=st.sampled_from(SPLITS))
def test_transition_lies_on_both_features(seed, split):
    kinds, ia, ib = split
    rng, table, q0, contacts = _scene(seed, kinds)
    fa = feature_for(table, [contacts[i] for i in ia])
    fb = feature_for(table, [contacts[i] for i in ib])
    obs_a = fa.project(q0 + rng.normal(0, 0.003, (3, 3)))
    obs_b = fb.project(q0 + rng.normal(0, 0.003, (3, 3)))
    q, info = transition_point(table, fa, fb, obs_a, obs_b)
    assert info["method"] == "closed-form"
    assert info["residual_a"] < 1e-9 and info["residual_b"] < 1e-9
    union = feature_for(table, contacts)
    if union.dimension == 0:  # q0 is one solution; with near-tangent roots another may be nearer the data
        near = lambda p: np.min(np.max(np.abs(union.candidates - p), axis=1))  # noqa: E731
        assert near(q0) < 1e-8 and near(q) < 1e-8 and np.max(np.abs(q - q0)) < 0.02, (q, q0, info)
    else:  # an edge can move far in (x, y) per radian: compare theta, then the in-slice position
        assert abs(q[2] - q0[2]) < 0.02
        if union.dimension > 1 or not isinstance(union, ThetaEdge):
            assert np.max(np.abs(q[:2] - q0[:2])) < 0.05, (q, q0, info)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), kinds=st.sampled_from([("ve", "ev"), ("ve", "ve"), ("ev", "ev")]))
def test_alternating_projection_reaches_the_closed_form(seed, kinds):
    rng, table, q0, contacts = _scene(seed, kinds)
    fa, fb = feature_for(table, contacts[:1]), feature_for(table, contacts[1:])
    edge = feature_for(table, contacts)
    assume(isinstance(edge, ThetaEdge))
    det = abs(edge.determinant([q0[2]])[0])
    assume(det > 0.2)  # nearly parallel facets need thousands of cycles (T8)
    start = q0 + np.r_[rng.normal(0, 0.05, 2), 0.0]
    ap = alternating_projection(fa, fb, start, tol=1e-12, max_cycles=5000)
    assert ap.converged
    assert np.allclose(ap.q, edge.point([[q0[2]]])[0], atol=1e-9)
    assert np.allclose(ap.q, q0, atol=1e-9)
