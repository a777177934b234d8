"""Second looks at a segmentation: the end runs scored for their neighbours' states, changes
between states that cannot follow each other directly made through their common state, and
the labels of frames whose run a moved boundary changed."""

import numpy as np

from apo_contacts.contacts import reduce_contacts
from apo_cspace.segment import Segmentation, segment_costs
from apo_cspace.select import score_set
from apo_cspace.states import adjacency, state_steps, with_implied

NEIGHBOUR_PASSES = 3


def with_neighbour_states(seg, states, table, features, poses, params, steps=None):
    """The segmentation again once every run's frames are also scored for its neighbours' states.

    A contact set is a candidate only near frames where its pairs were detected, so a run
    of frames whose noise hides a contact the part still makes (the floor of a corner
    seen 2 sigma high) may have no candidate with that contact, and the Viterbi path is
    forced to a neighbouring set that lacks it (it then fits a motion that did not happen,
    and at a demonstration's end extrapolates it). The state of an adjacent run is a
    plausible explanation of these frames: they are scored for it with the same cost, and
    the segmentation is chosen again, until its runs no longer change. Only the runs at
    the demonstration's two ends are tried: their free end is placed by nothing but their
    own frames. Interior runs are bounded by transitions and their boundaries placed by
    the hinge fits; trying them too grew corners passed through into short vertex runs
    (chamfered slot, 400 frames, 2 of 8 seeds).
    """
    cost = seg.cost.copy()
    scored = np.isfinite(cost)
    for _ in range(NEIGHBOUR_PASSES):
        grew = False
        last = len(seg.runs) - 1
        for k, j in ((0, 1), (last, last - 1)) if last > 0 else ():  # the end runs, by their neighbours
            (_, a, b), sid = seg.runs[k], seg.runs[j][0]
            idx = a + np.flatnonzero(~scored[a : b + 1, sid])
            if not len(idx):
                continue
            keep, c, _ = score_set(table, features, states[sid], poses[idx], params.selection)
            cost[idx, sid] = np.where(keep, c, np.inf)
            scored[idx, sid] = True
            grew = True
        if not grew:
            break
        new = segment_costs(cost, params.segmentation, steps)
        if new.runs == seg.runs:
            return new
        seg = new
    return seg


def relabel(seg, runs, states, table, features, sel_poses, sel_params, outlier_cost):
    """The segmentation with moved boundaries; frames that changed state are scored for it."""
    labels = seg.labels.copy()
    for sid, a, b in runs:
        labels[a : b + 1] = sid
    cost = seg.cost.copy()
    for i in np.flatnonzero((labels != seg.labels) & ~np.isfinite(cost[np.arange(len(labels)), labels])):  # not scored yet
        sid = labels[i]
        _, c, _ = score_set(table, features, states[sid], sel_poses[i : i + 1], sel_params)
        cost[i, sid] = c[0]
    outlier = cost[np.arange(len(labels)), labels] >= outlier_cost
    merged = []
    for sid, a, b in runs:
        if merged and merged[-1][0] == sid:
            merged[-1] = (sid, merged[-1][1], b)
        else:
            merged.append((sid, a, b))
    return Segmentation(labels, outlier, merged, cost)


CONNECT_PASSES = 4


def connected(seg, states, table, features, poses, params, steps):
    """The segmentation again where adjacent runs' states cannot follow each other directly.

    A change of two contact events between states whose features do not meet (adjacency)
    moves the part through their common contacts' state for a while (a peg seated in one
    bottom corner of a hole crossing the floor to the other). The Viterbi path may still jump
    it as if that took no time, when noise in a few frames favours the far state by more than
    the two switches. Every such change out of either state is then forbidden (one c-space
    vertex has several contact-set names, and the path would jump to the next name), the
    frames of both runs are scored for the common state (``states`` grows when it is new), and
    the segmentation is chosen again: it now pays for the crossing with frames of the common
    state, or does not make it. Returns (segmentation, steps).
    """
    cost, steps = seg.cost, np.asarray(steps, dtype=float)
    for _ in range(CONNECT_PASSES):
        adjacent = adjacency(table, features, states, steps)
        jumps = [(k, a, b) for k, ((a, *_), (b, *_)) in enumerate(zip(seg.runs, seg.runs[1:], strict=False))
                 if not adjacent(a, b)]
        if not jumps:
            break
        for k, a, b in jumps:
            for end in (a, b):
                far = [x for x in range(len(states)) if x != end and not adjacent(end, x)]
                steps[end, far] = steps[far, end] = np.inf
            common = reduce_contacts(with_implied(table, states[a]) & with_implied(table, states[b]), table)
            if common not in states:
                states.append(common)
                cost = np.column_stack([cost, np.full(len(cost), np.inf)])
                grown = state_steps(table, features, states).astype(float)
                grown[: len(steps), : len(steps)] = steps  # the forbidden changes stay forbidden
                steps = grown
            sid = states.index(common)
            first, last = seg.runs[k][1], seg.runs[k + 1][2]
            idx = first + np.flatnonzero(~np.isfinite(cost[first : last + 1, sid]))
            if len(idx):
                keep, c, _ = score_set(table, features, common, poses[idx], params.selection)
                cost[idx, sid] = np.where(keep, c, np.inf)
        seg = segment_costs(cost, params.segmentation, steps)
    return seg, steps
