"""Where exactly a contact is made or lost: hinge fits on the changing contact's residual.

Per-frame selection needs an Occam term (select.py), and that term biases every boundary
towards the side with more contacts: a part still 0.5 mm short of a wall is labelled as
touching it. The geometry gives a sharper signal. Across a boundary between segments A
and B, each contact gained (in B, not in A) has a constraint residual that is ~0 (noise)
on B's side and grows roughly linearly with time away from the boundary on A's side; a
contact lost is the mirror image. For every candidate boundary time tau in a window we
fit s_i = slope * max(0, tau - t_i) (gained) or slope * max(0, t_i - tau) (lost), slope
>= 0, by least squares, and move the boundary to the tau with the smallest residual.
"""

import numpy as np

from apo_cspace.constraints import residual_and_jacobian

MIN_RUN = 1  # frames a segment keeps at least


def contact_signal(table, contact, poses):
    """(N,) size of one contact's constraint residual (the norm of its rows).

    Unsigned: a contact that is lost by sliding off the end of its edge leaves its
    vertex on either side of the edge's line.
    """
    g, _ = residual_and_jacobian(table, contact, poses)
    return np.sqrt(np.sum(g**2, axis=1))


def hinge_sse(t, s, tau, gained):
    """Least-squares residual of s ~ slope * hinge(tau) with slope >= 0."""
    h = np.maximum(0.0, tau - t) if gained else np.maximum(0.0, t - tau)
    hh = float(h @ h)
    slope = max(0.0, float(s @ h) / hh) if hh > 0 else 0.0
    r = s - slope * h
    return float(r @ r)


def refine_boundaries(table, t, poses, runs, states, window):
    """Move each boundary of runs [(state id, first, last)] to its best hinge-fit position."""
    runs = [list(r) for r in runs]
    for k in range(len(runs) - 1):
        a, b = runs[k], runs[k + 1]
        sa, sb = states[a[0]], states[b[0]]
        changes = [(c, True) for c in sb - sa] + [(c, False) for c in sa - sb]
        if not changes:
            continue
        lo = max(a[1] + MIN_RUN, a[2] - window)
        hi = min(b[2] - MIN_RUN + 1, b[1] + window)
        f0, f1 = max(a[1], a[2] - 2 * window), min(b[2], b[1] + 2 * window)
        tt = t[f0 : f1 + 1]
        signals = [(contact_signal(table, c, poses[f0 : f1 + 1]), gained) for c, gained in changes]
        best = None
        for m in range(lo, hi + 1):  # m = first frame of b
            tau = 0.5 * (t[m - 1] + t[m])
            sse = sum(hinge_sse(tt, s, tau, gained) for s, gained in signals)
            if best is None or sse < best[0]:
                best = (sse, m)
        if best is not None:
            a[2], b[1] = best[1] - 1, best[1]
    return [tuple(r) for r in runs]


def drop_transit_runs(runs, max_len):
    """Give interior runs of at most max_len frames to their neighbours (split in the middle)."""
    runs = [list(r) for r in runs]
    k = 1
    while k < len(runs) - 1:
        sid, a, b = runs[k]
        if b - a + 1 > max_len:
            k += 1
            continue
        prev, nxt = runs[k - 1], runs[k + 1]
        if prev[0] == nxt[0]:
            runs[k - 1 : k + 2] = [[prev[0], prev[1], nxt[2]]]
        else:
            mid = (a + b + 1) // 2
            prev[2], nxt[1] = mid - 1, mid
            del runs[k]
        k = max(1, k - 1)
    return [tuple(r) for r in runs]
