"""Segmentation (paper eq. 15) robust to flicker and outliers: a Viterbi path over states.

The paper segments the per-observation choice into contiguous runs. With pose noise the
per-frame choice flickers near transitions, and one bad frame would split a segment. We
therefore choose the whole sequence of contact states at once, minimising

    sum_i min(cost_i(state_i), outlier_cost) + switch_cost * (number of state changes)

(a hidden-Markov MAP estimate with a truncated, i.e. robust, observation cost). A frame
whose cost hits the truncation is an outlier: it keeps its segment's state, and the
model later gives it the segment's estimate instead of its own projection.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegmentParams:
    switch_cost: float = 10.0  # sigma^2 units: a change must be worth ~3 sigma
    outlier_cost: float = 50.0  # truncation of the per-frame cost (~7 sigma)


@dataclass
class Segmentation:
    labels: np.ndarray  # (N,) state id per observation
    outlier: np.ndarray  # (N,) bool
    runs: list  # [(state id, first index, last index)] in time order
    cost: np.ndarray = None  # (N, S) per-frame cost matrix the labels were chosen from


def cost_matrix(candidates, n):
    """Dense (N, S) cost with +inf where a state is not a candidate at a frame."""
    cost = np.full((n, len(candidates.states)), np.inf)
    np.minimum.at(cost, (candidates.frame_index, candidates.frame_state), candidates.cost)
    return cost


def viterbi(cost, params):
    """Minimum-cost state sequence for an (N, S) cost matrix (inf = unavailable)."""
    n, s = cost.shape
    robust = np.minimum(cost, params.outlier_cost)
    acc = robust[0].copy()
    back = np.zeros((n, s), dtype=np.int32)
    for i in range(1, n):
        best = int(np.argmin(acc))
        switch = acc[best] + params.switch_cost
        stay = acc
        use_switch = switch < stay
        back[i] = np.where(use_switch, best, np.arange(s))
        acc = np.where(use_switch, switch, stay) + robust[i]
    labels = np.empty(n, dtype=np.int32)
    labels[-1] = int(np.argmin(acc))
    for i in range(n - 1, 0, -1):
        labels[i - 1] = back[i, labels[i]]
    return labels


def segment(candidates, n, params=SegmentParams()):
    """Segment n observations from their candidate costs."""
    return segment_costs(cost_matrix(candidates, n), params)


def segment_costs(cost, params=SegmentParams()):
    """Segment observations from a dense (N, S) cost matrix (inf = not a candidate)."""
    n = len(cost)
    labels = viterbi(cost, params)
    outlier = cost[np.arange(n), labels] >= params.outlier_cost
    runs = []
    start = 0
    for i in range(1, n + 1):
        if i == n or labels[i] != labels[start]:
            runs.append((int(labels[start]), start, i - 1))
            start = i
    return Segmentation(labels, outlier, runs, cost)
