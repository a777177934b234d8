"""Pinned curve fits and the Viterbi segmentation, on synthetic data with known answers."""

import numpy as np

from apo_cspace.pathfit import fit_pinned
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
