"""Segmentation (paper eq. 15) robust to flicker and outliers: a Viterbi path over states.

The paper segments the per-observation choice into contiguous runs. With pose noise the
per-frame choice flickers near transitions, and one bad frame would split a segment. We
therefore choose the whole sequence of contact states at once, minimising

    sum_i min(cost_i(state_i), outlier_cost) + switch_cost * (number of state changes)

(a hidden-Markov MAP estimate with a truncated, i.e. robust, observation cost). A frame
whose cost hits the truncation is an outlier: it keeps its segment's state, and the
model later gives it the segment's estimate instead of its own projection.

A state change is counted in contact events (``steps``, from the states' contact sets,
see ``transition_steps``): gaining or losing contacts, one contact set contained in the
other, is one event; a change between two sets neither of which contains the other
that do not meet along a common boundary (from a vertex on one wall of a tight hole to an
edge flush on the other) cannot happen in one event. The part must pass through a state that
holds both or one that holds their common contacts, so it is two events and costs two
switches, exactly what the Viterbi path would pay to visit that intermediate state
explicitly. Without it, in a tight hole where both walls explain the frames equally
well, a run on the wrong wall costs the same as the right one.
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


def transition_steps(states, implied, meet=None, memo=None):
    """(S, S) number of contact events of each state change (0 on the diagonal).

    ``implied(contacts)`` is a contact set with every contact it implies (an ee contact
    implies its vertices' ve contacts). A change is one event when one state's implied
    set contains the other's and the larger state has at most one contact beyond it (a
    contact made or lost; two independent contacts are not made at the same instant), or
    when ``meet(a, b)`` says some configuration makes both (a vertex sliding over a corner
    crosses from one facet into the next there); else it is two. ``memo`` (a dict) keeps
    each pair's count: it depends on the scene only, and the same states recur over logs.
    """
    memo = {} if memo is None else memo
    full = [implied(s) for s in states]
    k = len(states)
    steps = np.full((k, k), 2, dtype=np.int32)
    for a in range(k):
        for b in range(a + 1, k):
            key = (states[a], states[b])
            one = memo.get(key)
            if one is None:
                one = memo[key] = _one_event(states[a], states[b], full[a], full[b], meet)
            if one:
                steps[a, b] = steps[b, a] = 1
        steps[a, a] = 0
    return steps


def _one_event(sa, sb, fa, fb, meet):
    """True if the change between states sa and sb (implied sets fa, fb) is one contact event."""
    (lo, full_lo), (hi, full_hi) = ((sa, fa), (sb, fb)) if len(fa) <= len(fb) else ((sb, fb), (sa, fa))
    if full_lo <= full_hi:
        return len(hi - full_lo) <= 1  # two contacts made at once are two events
    return meet is not None and meet(sa, sb)


def viterbi(cost, params, steps=None):
    """Minimum-cost state sequence for an (N, S) cost matrix (inf = unavailable).

    ``steps`` (S, S): contact events of each state change (transition_steps); None = one each.
    """
    n, s = cost.shape
    robust = np.minimum(cost, params.outlier_cost)
    acc = robust[0].copy()
    back = np.zeros((n, s), dtype=np.int32)
    states = np.arange(s)
    if steps is None:
        steps = 1 - np.eye(s, dtype=int)
    w = params.switch_cost * np.asarray(steps, dtype=float)
    np.fill_diagonal(w, np.inf)  # staying is the `stay` branch
    for i in range(1, n):
        via = acc[:, None] + w  # via[r, k]: from state r into state k
        best = np.argmin(via, axis=0)
        switch = via[best, states]
        use_switch = switch < acc
        back[i] = np.where(use_switch, best, states)
        acc = np.where(use_switch, switch, acc) + robust[i]
    labels = np.empty(n, dtype=np.int32)
    labels[-1] = int(np.argmin(acc))
    for i in range(n - 1, 0, -1):
        labels[i - 1] = back[i, labels[i]]
    return labels


def segment(candidates, n, params=SegmentParams(), steps=None):
    """Segment n observations from their candidate costs (steps: see viterbi)."""
    return segment_costs(cost_matrix(candidates, n), params, steps)


def segment_costs(cost, params=SegmentParams(), steps=None):
    """Segment observations from a dense (N, S) cost matrix (inf = not a candidate)."""
    n = len(cost)
    labels = viterbi(cost, params, steps)
    outlier = cost[np.arange(n), labels] >= params.outlier_cost
    runs = []
    start = 0
    for i in range(1, n + 1):
        if i == n or labels[i] != labels[start]:
            runs.append((int(labels[start]), start, i - 1))
            start = i
    return Segmentation(labels, outlier, runs, cost)
