"""Keeping a modeled path out of the fixed parts: push-out of samples, splitting of intervals.

A segment's fitted curve lies on its feature, but a sample can overshoot into the surface
the next segment touches, and the straight interval between two samples that each at most
touch can still cut a part's corner. The path is checked as the executor checks it
(apo_execution.validate): every configuration on the straight interval between two
samples, at most CLEAR_STEP apart (rho-weighted), finer than the executor's 0.25 mm. An
interval deeper than CLEAR_TOL is split, at most CLEAR_SPLITS times.

The ``*_many`` forms take several segments' samples at once: one penetration query for all
of them costs little more than one for a single segment (most of a query is fixed cost).
"""

import numpy as np

from apo_contacts.collision import clearance, penetration_depth
from apo_contacts.contacts import reduce_contacts
from apo_contacts.detect import detect_pairs, true_contacts
from apo_contacts.scene import Tolerances
from apo_cspace.features import InfeasibleContactSet
from apo_cspace.features.base import unwrap_to
from apo_cspace.nearest import nearest
from apo_cspace.numeric import config_distance

PENETRATION_TOL = 1e-9  # m: a path sample deeper than this is pushed out onto the surface
PUSH_BAND = 5e-4  # m: how far a penetrating sample may move onto the surface it touches
PUSH_CONTACTS = 2  # contacts a penetrating configuration may gain when pushed out
VERTEX_CONTACT_EPS = 1e-7  # m: contacts that hold exactly at a c-space vertex
CLEAR_STEP = 5e-5  # m
CLEAR_TOL = 5e-7  # m
CLEAR_SPLITS = 10
# Bounds that do not depend on the data being kind (an outlier-driven fit deep in a part):
CLEAR_BUDGET = 1  # samples a segment's path may gain by splitting, per sample it had (+ 64)
PUSH_DEPTH_MAX = 1e-3  # m: the push band grows with the depth up to this
PUSH_PAIRS = 4  # contacts tried per pushed sample (the first detected within the band)
PUSH_DEEPER = 2  # of those that still penetrate, the nearest this many are grown by one more


def unwrap_like(q, ref):
    """q (..., 3) with theta moved by whole turns to the branch of ref (..., 3)."""
    q = q.copy()
    q[..., 2] = unwrap_to(q[..., 2], ref[..., 2])
    return q


def interval_depth(table, q, step=CLEAR_STEP):
    """Deepest penetration (m) along each interval (M - 1,) of the piecewise-linear path q (M, 3).

    The executor's notion (apo_execution.validate.densify, both by interval_samples):
    configurations on the straight interval at most ``step`` apart in the rho-weighted metric,
    both ends included.
    """
    q = np.asarray(q, dtype=float)
    if len(q) < 2:
        return np.zeros(0)
    d = np.diff(q, axis=0)
    out = np.zeros(len(d))
    # No point of the part moves farther than |dxy| + r |dtheta| along an interval, so one
    # whose end clearances add up to more than that touches nothing: skip densifying it.
    clear = clearance(table, q)
    sweep = np.hypot(d[:, 0], d[:, 1]) + table.m_radius * np.abs(d[:, 2])
    near = np.flatnonzero(clear[:-1] + clear[1:] <= sweep)
    if not len(near):
        return out
    pts, owner = interval_samples(q[near], d[near], step, table.m_radius)
    np.maximum.at(out, near[owner], penetration_depth(table, pts))
    return out


def interval_samples(start, delta, step, rho, both_ends=True):
    """Configurations on straight intervals start -> start + delta (K, 3), at most ``step`` apart
    in the rho-weighted metric, and the interval (index into K) each lies on: both ends of every
    interval, or only its start (``both_ends`` False: consecutive intervals of one path)."""
    length = np.sqrt(delta[:, 0] ** 2 + delta[:, 1] ** 2 + (rho * delta[:, 2]) ** 2)
    n = np.maximum(1, np.ceil(length / step).astype(int))
    per = n + 1 if both_ends else n
    owner = np.repeat(np.arange(len(delta)), per)
    frac = (np.arange(len(owner)) - np.repeat(np.cumsum(per) - per, per)) / n[owner]
    return start[owner] + frac[:, None] * delta[owner], owner


def interval_depth_many(table, paths, step=CLEAR_STEP):
    """interval_depth of each of several paths [(M_k, 3)] in one query -> [(M_k - 1,)]."""
    sizes = [len(q) for q in paths]
    depth = interval_depth(table, np.concatenate(paths), step)
    starts = np.cumsum([0, *sizes[:-1]])
    # the interval from one path's last sample to the next path's first belongs to neither
    return [depth[a : a + max(m - 1, 0)] for a, m in zip(starts, sizes, strict=True)]


def clear_path(table, features, state, on_curve, times, q, depth=None, tol=CLEAR_TOL):
    """Samples (times, q) of a segment's path with every interval that cuts into a part split.

    Such an interval gets one more sample (_contact_split, else the curve ``on_curve`` at its
    mid time, pushed out) until it is clear or CLEAR_SPLITS halvings were made. ``depth``:
    interval_depth of q when already known. Returns the samples and the depth of every
    interval between them.
    """
    budget = CLEAR_BUDGET * len(q) + 64
    for _ in range(CLEAR_SPLITS):
        depth = interval_depth(table, q) if depth is None else depth
        bad = np.flatnonzero(depth > tol)
        if not len(bad):
            return times, q, depth
        bad = bad[np.argsort(-depth[bad], kind="stable")[:budget]]  # the deepest first
        bad.sort()
        budget -= len(bad)
        if not len(bad):
            break
        ends = np.unique(np.concatenate([bad, bad + 1]))
        held = dict(zip(ends, true_contacts(table, q[ends], eps=VERTEX_CONTACT_EPS), strict=True))
        new_t = 0.5 * (times[bad] + times[bad + 1])
        new_q = np.full((len(bad), 3), np.nan)
        for j, i in enumerate(bad):
            got = _contact_split(table, features, state, times[i : i + 2], q[i : i + 2],
                                 held[i] - state, held[i + 1] - state)
            if got is not None:
                new_t[j], new_q[j] = got
        rest = np.flatnonzero(np.isnan(new_q[:, 0]))
        if len(rest):
            new_q[rest] = push_out(table, features, state, on_curve(new_t[rest]))
        order = np.argsort(np.concatenate([times, new_t]), kind="stable")
        times = np.concatenate([times, new_t])[order]
        q = np.concatenate([q, new_q])[order]
        depth = None
    return times, q, interval_depth(table, q)


def _contact_split(table, features, state, tt, qq, held_a, held_b):
    """(time, configuration) splitting an interval qq (2, 3) at times tt (2,) by contact, or None.

    Both ends make a contact the segment's state does not: when it is the same one, the
    interval's midpoint moved onto that contact (the path slides along it); when they
    differ (one end pushed onto a hole's top face, the other onto its wall), the nearest
    configuration making both (the corner the path must go round). Its time is
    proportional to its distance from the two ends. None when neither applies or that
    point penetrates (the caller then splits the curve at the mid time).
    """
    extra = (held_a & held_b) or (held_a | held_b if held_a and held_b else frozenset())
    if not extra:
        return None
    try:
        cand = nearest(features.get(reduce_contacts(state | extra, table)), 0.5 * (qq[:1] + qq[1:]))
    except InfeasibleContactSet:
        return None
    if penetration_depth(table, cand)[0] > PENETRATION_TOL:
        return None
    da, db = config_distance(np.repeat(cand, 2, axis=0), qq, table.m_radius)
    span = float(config_distance(qq[:1], qq[1:], table.m_radius)[0])
    if min(da, db) <= 1e-12 or da + db > 2.0 * (PUSH_BAND + span):
        return None
    w = float(np.clip(da / (da + db), 0.05, 0.95))
    return tt[0] + w * (tt[1] - tt[0]), unwrap_like(cand[0], qq[0])


def push_out(table, features, state, q, tol=PENETRATION_TOL):
    """Configurations q (M, 3) of a segment, those that penetrate moved onto the contact they make.

    A penetrating sample is replaced by the nearest configuration on the feature of the
    segment's contacts plus the penetrating pair (plus, if that still penetrates, one more):
    it then touches that surface exactly and still lies on its own segment's feature (which
    contains that intersection). It may move PUSH_BAND plus twice its depth; a sample with
    no such configuration is left as it is.
    """
    return push_out_many(table, features, [state], [q], tol)[0][0]


def push_out_many(table, features, states, arrays, tol=PENETRATION_TOL):
    """push_out of several segments' samples (state k owns arrays[k]) with one penetration
    query -> (pushed arrays, their penetration depths (M_k,) after the push)."""
    sizes = [len(q) for q in arrays]
    pen_all = penetration_depth(table, np.concatenate(arrays))
    out, depths = [], []
    for state, q, pen in zip(states, arrays, np.split(pen_all, np.cumsum(sizes)[:-1]), strict=True):
        bad = np.flatnonzero(pen > tol)
        if len(bad):
            q, pen = q.copy(), pen.copy()
        for i in bad:
            band = PUSH_BAND + 2.0 * min(float(pen[i]), PUSH_DEPTH_MAX)
            best = _push_one(table, features, state, q[i : i + 1], q[i : i + 1], band, tol, PUSH_CONTACTS)
            if best is not None:
                _, q[i], pen[i] = best
        out.append(q)
        depths.append(pen)
    return out, depths


def _push_one(table, features, state, q, origin, band, tol, gains):
    """(distance from origin, configuration, its depth) nearest to ``origin`` on the feature of
    ``state`` plus up to ``gains`` contacts detected at q (1, 3) that does not penetrate; or None."""
    loose = Tolerances(ve=band, vv=band, ee_angle=1e-3, ee_offset=band)
    best, deeper = None, []
    for c in [c for c in detect_pairs(table, q, loose)[0] if c not in state][:PUSH_PAIRS]:
        try:
            grown = reduce_contacts(state | {c}, table)
            feat = features.get(grown)
        except InfeasibleContactSet:
            continue
        cand = nearest(feat, origin)
        d = float(config_distance(cand, origin, table.m_radius)[0])
        if d > band:
            continue
        depth = float(penetration_depth(table, cand)[0])
        if depth <= tol:
            if best is None or d < best[0]:
                best = (d, cand[0], depth)
        elif gains > 1:
            deeper.append((d, grown, cand))
    if best is None:
        for _, grown, cand in sorted(deeper, key=lambda e: e[0])[:PUSH_DEEPER]:
            got = _push_one(table, features, grown, cand, origin, band, tol, gains - 1)
            if got is not None and (best is None or got[0] < best[0]):
                best = got
    return best
