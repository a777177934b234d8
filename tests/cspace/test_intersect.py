"""Transition points: closed form on the union feature, alternating projection, numeric fallback."""

import copy

import numpy as np
import pytest

import apo_cspace.intersect as intersect
from apo_contacts.contacts import Contact as C
from apo_cspace.features import FeatureCache, InfeasibleContactSet, feature_for
from apo_cspace.intersect import alternating_projection, closest_points, fit_at_transition, transition_point

VE = C("ve", "peg/v1", "right/e3")  # BR on the right wall
EV = C("ev", "peg/e3", "left/v2")  # left side on b1
VV = C("vv", "peg/v1", "right/v3")  # BR on b2


@pytest.fixture(scope="module")
def t3(hole):
    return feature_for(hole, [VE]), feature_for(hole, [EV]), feature_for(hole, [VE, EV])


@pytest.mark.parametrize("theta, lo, hi", [(0.2, 400, 500), (0.6, 40, 60)])
def test_t8_alternating_projection_is_slow_when_nearly_parallel(t3, theta, lo, hi):
    fa, fb, edge = t3
    truth = edge.point([[theta]])[0]
    ap = alternating_projection(fa, fb, truth + [0.0, 0.3, 0.0], tol=1e-9)
    assert ap.converged and lo <= ap.cycles <= hi  # the note: 446 cycles at 0.2, 51 at 0.6
    assert np.allclose(ap.q, truth, atol=1e-8)


def test_closed_form_is_exact_and_agrees_with_alternating_projection(hole, t3):
    fa, fb, edge = t3
    obs = edge.point(np.array([[0.2]] * 4))
    q, info = transition_point(hole, fa, fb, obs, obs, cross_check=True)
    assert info["method"] == "closed-form" and info["feature"] == "edge-class3"
    assert np.allclose(q, edge.point([[0.2]])[0], atol=1e-15)
    assert info["residual_a"] < 1e-14 and info["residual_b"] < 1e-14
    start = obs + [0.0, 0.3, 0.0]
    q2, info2 = transition_point(hole, fa, fb, start, start, cross_check=True)
    assert np.allclose(q2, q, atol=1e-14)  # the closed form ignores where (x, y) were observed
    assert info2["cross_check"]["converged"] and info2["cross_check"]["cycles"] > 300
    assert info2["cross_check"]["distance_to_union"] < 1e-8


def test_without_a_union_feature_alternating_projection_takes_over(hole, t3, monkeypatch):
    fa, fb, edge = t3

    def no_feature(table, contacts):
        raise InfeasibleContactSet("pretend")

    monkeypatch.setattr(intersect, "feature_for", no_feature)
    obs = edge.point(np.array([[0.6]] * 3)) + [0.0, 0.2, 0.0]
    q, info = transition_point(hole, fa, fb, obs, obs)
    assert info["method"] == "alternating" and 20 < info["cycles"] < 100
    assert np.allclose(q, edge.point([[0.6]])[0], atol=1e-9)


def test_parallel_facets_fall_back_to_the_numeric_search(hole):
    """T5's facets (both peg sides on the two corners) are parallel in every slice: AP stalls."""
    fa = feature_for(hole, [C("ev", "peg/e3", "left/v2")])
    fb = feature_for(hole, [C("ev", "peg/e1", "right/v3")])
    obs = np.array([[0.0, 1.0, 0.55]])
    q, info = transition_point(hole, fa, fb, obs, obs)
    assert info["union"].count("ev:") == 2 and info["feature"] is None
    assert info["method"] == "numeric" and info["gap"] < 1e-8
    assert q[2] == pytest.approx(0.5856855, abs=1e-6)  # they meet only at T5's theta*
    assert info["residual_a"] < 1e-8 and info["residual_b"] < 1e-8


def test_edge_to_vertex_and_vertex_to_edge(hole, t3):
    _, _, edge = t3
    vertex = feature_for(hole, [EV, VV])
    obs = edge.point(np.array([[0.57], [0.58]]))
    q, info = transition_point(hole, edge, vertex, obs, vertex.project(obs))
    assert info["feature"] == "vertex" and np.allclose(q, vertex.q)
    wedge = feature_for(hole, [VE, C("ve", "peg/v3", "left/e1")])
    down = wedge.point(np.array([[4.0], [4.5]]))
    q2, info2 = transition_point(hole, edge, wedge, edge.point([[0.11], [0.105]]), down)
    assert info2["feature"] == "vertex"  # T3's lower end, where the diagonal wedge starts
    assert np.allclose(q2, [0.0, -1.886796, 0.102822], atol=1e-6)


def test_facet_to_edge_lies_on_both(hole, t3):
    fa, _, edge = t3
    rng = np.random.default_rng(3)
    on_facet = fa.point(np.column_stack([np.linspace(1.2, 1.7, 5), np.full(5, 0.25)]))
    on_edge = edge.point(np.linspace(0.25, 0.3, 5)[:, None])
    obs_a = on_facet + rng.normal(0, 1e-3, on_facet.shape)
    obs_b = on_edge + rng.normal(0, 1e-3, on_edge.shape)
    q, info = transition_point(hole, fa, edge, obs_a, obs_b, cache=FeatureCache(hole))
    assert info["method"] == "closed-form" and info["feature"] == "edge-class3"
    assert info["residual_a"] < 1e-12 and info["residual_b"] < 1e-12
    assert abs(q[2] - 0.25) < 0.01


def test_free_space_to_contact_and_back(hole, t3):
    free = feature_for(hole, [])
    fa = t3[0]
    u = np.column_stack([np.linspace(1.0, 1.4, 6), np.linspace(0.10, 0.15, 6)])
    on = fa.point(u)
    approach = on[:3] + np.array([[-0.03, 0, 0], [-0.02, 0, 0], [-0.01, 0, 0]])  # off the wall, moving in
    q, info = transition_point(hole, free, fa, approach, on[3:])
    assert info["feature"] == "facet-ve" and info["residual_b"] < 1e-12
    assert 0.11 < q[2] < 0.13 and 1.1 < fa.params(q)[0, 0] < 1.3  # between the last free and first contact pose
    q2, info2 = transition_point(hole, fa, free, on[3:], on[3:] - [0.02, 0, 0])
    assert info2["feature"] == "facet-ve" and info2["residual_a"] < 1e-12


def test_theta_from_neighbours_beats_the_last_noisy_observation(hole, t3):
    """Slide down the wall at theta 0.3, then rotate on the class-3 edge: noisy sigma 0.01 rad."""
    fa, _, edge = t3
    theta_star = 0.3
    truth = edge.point([[theta_star]])[0]
    p_star = fa.params(truth[None])[0, 0]
    ta, tb = np.arange(-5.0, 0.0), np.arange(0.0, 5.0)  # transition at -0.5
    clean_a = fa.point(np.column_stack([p_star - 0.02 * (ta + 0.5), np.full(5, theta_star)]))
    clean_b = edge.point((theta_star + 0.004 * (tb + 0.5))[:, None])
    rng = np.random.default_rng(7)
    err_fit, err_last = [], []
    for _ in range(300):
        obs_a = clean_a + rng.normal(0, [0.002, 0.002, 0.01], clean_a.shape)
        obs_b = clean_b + rng.normal(0, [0.002, 0.002, 0.01], clean_b.shape)
        q, _ = transition_point(hole, fa, edge, obs_a, obs_b)
        err_fit.append(abs(q[2] - theta_star))
        err_last.append(abs(obs_a[-1, 2] - theta_star))
    assert np.mean(err_fit) < 0.8 * np.mean(err_last)


def test_kinked_fit_follows_a_speed_change(hole, t3):
    """Still on the facet, then rotating fast on the edge: the kinked fit over 5 a side is unbiased."""
    fa, _, edge = t3
    ta, tb = np.arange(-5.0, 0.0), np.arange(0.0, 5.0)
    obs_a = fa.point(np.column_stack([np.full(5, 1.5), np.full(5, 0.3)]))
    obs_b = edge.point((0.3 + 0.02 * (tb + 0.5))[:, None])
    q, _ = transition_point(hole, fa, edge, obs_a, obs_b, t_a=ta, t_b=tb, fit="kink", window=None)
    assert q[2] == pytest.approx(0.3, abs=1e-12)
    q_line, _ = transition_point(hole, fa, edge, obs_a, obs_b, t_a=ta, t_b=tb, fit="line", window=None)
    assert abs(q_line[2] - 0.3) > 0.01  # one straight line through both sides is biased here


def test_fit_at_transition_recovers_a_kinked_line():
    ta, tb = np.arange(-4.0, 0.0), np.arange(0.0, 4.0)
    ya = (2.0 + 0.5 * (ta + 0.5))[:, None]
    yb = (2.0 - 1.5 * (tb + 0.5))[:, None]
    assert fit_at_transition(ta, ya, tb, yb, -0.5, fit="kink") == pytest.approx([2.0])
    one = fit_at_transition(ta[:1], ya[:1], tb[:1], yb[:1], -0.5)  # one sample a side: a single line
    assert one == pytest.approx([np.interp(-0.5, [ta[0], tb[0]], [ya[0, 0], yb[0, 0]])])
    assert fit_at_transition(ta[:1], ya[:1], tb[:0], yb[:0], -0.5) == pytest.approx(ya[0])


def test_closest_points_between_disjoint_edges(hole):
    """Two vv circles around different corners never meet: LM finds the metric-nearest pair (grid check)."""
    a = feature_for(hole, [C("vv", "peg/v0", "left/v2")])
    b = feature_for(hole, [C("vv", "peg/v0", "right/v3")])
    q, gap = closest_points(a, b, np.array([0.0, 2.0, 0.0]))
    th = np.linspace(-1.0, 1.0, 401)
    pa, pb = a.point(th[:, None]), b.point(th[:, None])
    d = pa[:, None, :] - pb[None, :, :]
    d[..., 2] *= hole.m_radius
    grid_min = np.sqrt(np.min(np.sum(d**2, axis=2)))
    assert gap <= grid_min + 1e-9 and gap > grid_min - 1e-3 and gap > 1.0
    assert np.isfinite(q).all()


def test_one_sided_and_empty_windows(hole, t3):
    fa, _, edge = t3
    obs = edge.point([[0.2], [0.21]])
    q, info = transition_point(hole, fa, edge, np.zeros((0, 3)), obs, t_a=[], t_b=[1.0, 2.0])
    assert info["method"] == "closed-form" and q[2] == pytest.approx(0.2)
    q, _ = transition_point(hole, fa, edge, obs[:1], np.zeros((0, 3)))
    assert q[2] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="at least one"):
        transition_point(hole, fa, edge, np.zeros((0, 3)), np.zeros((0, 3)))


def test_transition_is_clamped_to_the_union_edges_valid_range(hole, t3):
    """Observations just past T3's upper end (theta 0.5857): the transition is put at that end."""
    fa, _, edge = t3
    obs_a = fa.point(np.column_stack([np.full(4, 0.5), np.full(4, 0.60)]))
    obs_b = edge.point(np.full((4, 1), 0.60))
    q, info = transition_point(hole, fa, edge, obs_a, obs_b)
    assert q[2] == pytest.approx(0.5856855, abs=1e-6) and info["validity_b"] > -1e-9


def test_clamp_refines_only_the_nearest_of_many_intervals(hole, t3):
    """An edge whose validity changes sign 80 times: the clamp's answer is the nearest refined end
    of all valid_intervals() (or theta itself inside one), from two or three refined intervals."""
    def wavy(q_or_u):
        th = np.asarray(q_or_u, dtype=float)[:, -1]
        return np.sin(40 * th + 0.1) - 0.3

    def make():
        f = copy.copy(t3[2])
        f._bracket_cache = None
        f.validity, f.margin_on, f.angle_margin = wavy, wavy, lambda th: np.ones(np.size(th))
        return f

    full = make().valid_intervals()
    assert len(full) == 40
    for x in np.r_[np.linspace(-7, 7, 301), [lo for lo, _ in full[:5]], [hi + 1e-3 for _, hi in full[-5:]]]:
        f = make()
        got = intersect._clamp_to_valid(f, np.array([x]))[0]
        k = [np.round((x - 0.5 * (lo + hi)) / (2 * np.pi)) * 2 * np.pi for lo, hi in full]
        ivs = [(lo + s, hi + s) for (lo, hi), s in zip(full, k, strict=True)]
        if any(lo <= x <= hi for lo, hi in ivs):
            assert got == x
        else:
            ends = [lo if x < lo else hi for lo, hi in ivs]
            assert got == ends[int(np.argmin([abs(y - x) for y in ends]))]
        assert len(f._ends) <= 3
