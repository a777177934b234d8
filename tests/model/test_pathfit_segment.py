"""Pinned curve fits and the Viterbi segmentation, on synthetic data with known answers."""

import numpy as np

from apo_cspace.pathfit import fit_chain, fit_pinned
from apo_cspace.segment import SegmentParams, viterbi


def test_fit_is_pinned_and_smooths_noise():
    rng = np.random.default_rng(1)
    t = np.linspace(0.05, 0.95, 40)
    truth = np.sin(2 * t) + 0.3 * t**2
    u = truth + rng.normal(0, 0.01, len(t))
    curve = fit_pinned(t, u[:, None], 0.0, 1.0, start=[0.0], end=[np.sin(2) + 0.3])
    assert abs(curve(0.0)[0, 0] - 0.0) < 1e-12
    assert abs(curve(1.0)[0, 0] - (np.sin(2) + 0.3)) < 1e-12
    err_fit = np.sqrt(np.mean((curve(t)[:, 0] - truth) ** 2))
    err_raw = np.sqrt(np.mean((u - truth) ** 2))
    assert err_fit < 0.5 * err_raw


def test_fit_without_pins_follows_a_line():
    t = np.linspace(0, 1, 10)
    u = np.stack([2 * t + 1, -t], axis=1)
    curve = fit_pinned(t, u, 0.0, 1.0)
    np.testing.assert_allclose(curve(t), u, atol=1e-6)


def test_fit_with_no_interior_points_joins_the_pins():
    curve = fit_pinned(np.zeros(0), np.zeros((0, 2)), 0.0, 2.0, start=[0.0, 1.0], end=[2.0, 3.0])
    np.testing.assert_allclose(curve(1.0), [[1.0, 2.0]])


def test_an_ease_in_cubic_needs_two_bubble_terms():
    # a person starting from rest: u = tau^2 (2 - tau), exact with the hats and two bubbles
    t = np.linspace(0, 1, 12)
    u = (t**2 * (2 - t))[:, None]
    curve = fit_pinned(t, u, 0.0, 1.0)
    np.testing.assert_allclose(curve(t), u, atol=1e-9)
    assert curve.terms == [2]


def test_chain_shares_the_joint_between_a_short_and_a_long_piece():
    # a corner at t = 1 between two straight pieces: the chain recovers the corner exactly
    # from both pieces even when the short one has only two observations
    ta, tb = np.linspace(0, 0.9, 10), np.array([1.1, 1.2])
    ua, ub = (2 * ta)[:, None], (2 - (tb - 1))[:, None]
    ends = fit_chain([(ta, ua, 0.0, 1.0, [0]), (tb, ub, 1.0, 1.3, [0])])
    np.testing.assert_allclose(ends[:, 0], [0.0, 2.0, 1.7], atol=1e-12)


def test_chain_joint_is_weighted_by_the_data_of_both_pieces():
    rng = np.random.default_rng(3)
    errors = []
    for _ in range(200):
        ta, tb = np.linspace(0, 0.95, 20), np.linspace(1.05, 1.35, 4)
        ua = (2 * ta + rng.normal(0, 0.1, 20))[:, None]
        ub = (2 - (tb - 1) + rng.normal(0, 0.1, 4))[:, None]
        joint = fit_chain([(ta, ua, 0.0, 1.0, [0]), (tb, ub, 1.0, 1.4, [0])])[1, 0]
        short_alone = fit_pinned(tb, ub, 1.0, 1.4)(1.0)[0, 0]
        errors.append((joint - 2.0, short_alone - 2.0))
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    assert rms[0] < 0.5 * rms[1]


def test_chain_rest_places_the_joint_before_a_stop_better():
    # a slide into a stop: the last piece (8 frames) ends at rest; held so, the joint before
    # it is placed with less error than with the last piece's slope free
    rng = np.random.default_rng(4)
    errors = []
    for _ in range(200):
        ta, tb = np.linspace(0, 0.95, 20), np.linspace(1.05, 1.4, 8)
        sb = (tb - 1.0) / 0.4
        ua = (ta + rng.normal(0, 0.02, 20))[:, None]
        ub = (1.0 + 0.4 * (sb - 0.5 * sb**2) + rng.normal(0, 0.02, 8))[:, None]  # speed 1 -> 0
        pieces = [(ta, ua, 0.0, 1.0, [0]), (tb, ub, 1.0, 1.4, [1])]
        held = fit_chain(pieces, rest=(np.array([False]), np.array([True])))
        free = fit_chain(pieces)
        errors.append((held[1, 0] - 1.0, free[1, 0] - 1.0, held[2, 0] - 1.2, free[2, 0] - 1.2))
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    assert rms[0] < rms[1]
    assert rms[2] < 0.8 * rms[3]


def test_chain_keeps_fixed_end_points():
    t = np.linspace(0.1, 0.9, 5)
    ends = fit_chain([(t, np.c_[t, t], 0.0, 1.0, [0, 0]), (np.zeros(0), np.zeros((0, 2)), 1.0, 2.0, [0, 0])],
                     fixed={1: [1.0, 1.0], 2: [1.0, 1.0]})
    np.testing.assert_allclose(ends, [[0, 0], [1, 1], [1, 1]], atol=1e-12)


def test_viterbi_ignores_single_frame_flicker_and_keeps_real_changes():
    n = 30
    cost = np.full((n, 2), 5.0)
    cost[:15, 0] = 0.0
    cost[15:, 1] = 0.0
    cost[7] = [6.0, 0.0]  # a flicker frame that prefers state 1 slightly
    labels = viterbi(cost, SegmentParams(switch_cost=4.0, outlier_cost=50.0))
    assert list(labels[:15]) == [0] * 15
    assert list(labels[15:]) == [1] * 15


def test_viterbi_outlier_frame_stays_in_segment():
    cost = np.zeros((20, 2))
    cost[:, 1] = 9.0
    cost[10] = [1e6, 1e6]  # explained by nothing: truncated to outlier_cost for both
    labels = viterbi(cost, SegmentParams(switch_cost=16.0, outlier_cost=50.0))
    assert set(labels) == {0}
