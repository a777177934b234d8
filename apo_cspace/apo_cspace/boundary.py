"""Where exactly a contact is made or lost: hinge and kink fits across each boundary.

Per-frame selection needs an Occam term (select.py), and that term biases every boundary
towards the side with more contacts: a part still 0.5 mm short of a wall is labelled as
touching it. The geometry gives a sharper signal. Across a boundary between segments A
and B, each contact gained (in B, not in A) has constraint rows that are ~0 (noise) on
B's side and grow roughly linearly with time away from the boundary on A's side; a
contact lost is the mirror image. For every candidate boundary time tau in a window we
fit each signed row g_i = slope * max(0, tau - t_i) (gained) or slope * max(0, t_i - tau)
(lost) by least squares, slope >= 0 for a distance that is positive off the contact.

In a tight hole the changing contact's residual moves 0.02-0.1 mm a frame under 0.5 mm
of noise, and it alone places a boundary only to within several frames. The motion
itself changes there: the part is stopped by (or freed from) a constraint, so its
velocity kinks. The fit therefore also has a term for the observed poses (x, y, rho
theta) as one continuous, piecewise linear path with its kink at tau. The boundary moves
to the tau with the smallest sum of both residuals.
"""

import numpy as np

from apo_cspace.constraints import residual_and_jacobian

MIN_RUN = 1  # frames a segment keeps at least
FIT_FRAMES = 8  # frames beyond the candidate range the fits use, at least (low frame rates)
MERGE_FRAMES = 4  # a vertex passed through is merged when its runs span at most this, at least


def positive_rows(contact):
    """(R,) bool: the contact's residual rows that are distances >= 0 wherever it does not hold."""
    if contact.kind in ("ve", "ev"):
        return np.array([True])
    return np.array([False, True]) if contact.kind == "ee" else np.array([False, False])


def hinge_sse(t, g, tau, gained, positive):
    """(M,) least-squares residual of the rows of g (F, R) ~ slope_r * hinge(tau_m).

    The rows are signed: on the side where the contact holds their noise has zero mean.
    Their norm's mean is positive there, and a small slope near tau absorbs it: fitted to
    the norm, a slow boundary moved into the side where the contact holds by the whole window.
    """
    d = tau[:, None] - t[None, :]
    h = np.maximum(0.0, d if gained else -d)
    hh = np.maximum(np.sum(h * h, axis=1), np.finfo(float).tiny)
    slope = (h @ g) / hh[:, None]
    slope = np.where(positive[None, :], np.maximum(slope, 0.0), slope)
    r = g[None, :, :] - slope[:, None, :] * h[:, :, None]
    return np.sum(r * r, axis=(1, 2))


def kink_sse(t, y, tau):
    """(M,) least-squares residual of y (F, D) ~ a continuous piecewise linear path kinked at tau_m."""
    d = t[None, :] - tau[:, None]
    x = np.stack([np.ones_like(d), np.minimum(d, 0.0), np.maximum(d, 0.0)], axis=2)  # (M, F, 3)
    xtx = np.einsum("mfi,mfj->mij", x, x) + 1e-12 * np.eye(3)
    xty = np.einsum("mfi,fd->mid", x, y)
    beta = np.linalg.solve(xtx, xty)
    return float(np.sum(y * y)) - np.einsum("mid,mid->m", xty, beta)


def refine_boundaries(table, t, poses, runs, states, window, implied=None):
    """Move each boundary of runs [(state id, first, last)] to its best fit position.

    ``implied(contacts)``: the contacts a set implies (states.with_implied), to recognise the
    c-space vertex where two neighbouring states meet; None = the set itself.
    """
    runs = [list(r) for r in merge_passed_vertices(runs, states, max(2 * window, MERGE_FRAMES), implied)]
    for k in range(len(runs) - 1):
        a, b = runs[k], runs[k + 1]
        sa, sb = states[a[0]], states[b[0]]
        changes = [(c, True) for c in sb - sa] + [(c, False) for c in sa - sb]
        # the Occam bias has a known direction: search one window further that way
        lo = max(a[1] + MIN_RUN, a[2] - window * (2 if sa > sb else 1))
        hi = min(b[2] - MIN_RUN + 1, b[1] + window * (2 if sb > sa else 1))
        if not changes or hi < lo:
            continue
        margin = max(2 * window, FIT_FRAMES)
        f0, f1 = max(a[1], lo - margin), min(b[2], hi + margin)
        m = np.arange(lo, hi + 1)  # candidate first frames of b
        tau = 0.5 * (t[m - 1] + t[m])
        tt, q = t[f0 : f1 + 1], poses[f0 : f1 + 1]
        sse = sum(hinge_sse(tt, residual_and_jacobian(table, c, q)[0], tau, gained, positive_rows(c))
                  for c, gained in changes)
        y = np.column_stack([q[:, 0], q[:, 1], table.m_radius * q[:, 2]])
        sse = sse + kink_sse(tt, y - y.mean(axis=0), tau)
        best = int(m[np.argmin(sse)])
        a[2], b[1] = best - 1, best
    return [tuple(r) for r in runs]


def merge_passed_vertices(runs, states, max_len, implied=None):
    """Runs A, <short runs of A, C or a state implying A | C>, C as A, C (split in the middle).

    Passing from A to C where A's lost contact and C's gained one meet (a vertex sliding
    over a corner into flush contact) holds both for an instant; noise makes that a run
    of a few frames, or several flickering with A or C. Their boundaries have no hinge
    of their own to fit: the fit of the single boundary between A and C places it.
    """
    implied = implied or (lambda cs: cs)
    runs = [tuple(r) for r in runs]
    i = 0
    while i < len(runs) - 2:
        j = _passage_end(runs, i, states, max_len, implied)
        if j is not None:
            mid = (runs[i + 1][1] + runs[j - 1][2] + 1) // 2
            runs[i : j + 1] = [(runs[i][0], runs[i][1], mid - 1), (runs[j][0], mid, runs[j][2])]
        i += 1
    return runs


def _passage_end(runs, i, states, max_len, implied):
    """Index j of the run C that a passage through a vertex from runs[i] ends in, or None."""
    sa = states[runs[i][0]]
    for j in range(i + 2, len(runs)):
        if runs[j - 1][2] - runs[i + 1][1] + 1 > max_len:
            return None
        sc = states[runs[j][0]]
        inner = {states[r[0]] for r in runs[i + 1 : j]} - {sa, sc}
        if sa - sc and sc - sa and inner and all(sa | sc <= implied(v) for v in inner):
            return j
    return None


def drop_transit_runs(runs, max_len, adjacent=None):
    """Give interior runs of at most max_len frames to their neighbours (split in the middle).

    ``adjacent(a, b)`` (state ids; None = always True): whether state b may directly follow
    state a. A short run between two that may not is kept: it is the state the part passed
    through between them (a peg leaving one wall of a hole and turning flush on the other).
    """
    runs = [list(r) for r in runs]
    k = 1
    while k < len(runs) - 1:
        sid, a, b = runs[k]
        prev, nxt = runs[k - 1], runs[k + 1]
        if b - a + 1 > max_len or (prev[0] != nxt[0] and adjacent is not None and not adjacent(prev[0], nxt[0])):
            k += 1
            continue
        if prev[0] == nxt[0]:
            runs[k - 1 : k + 2] = [[prev[0], prev[1], nxt[2]]]
        else:
            mid = (a + b + 1) // 2
            prev[2], nxt[1] = mid - 1, mid
            del runs[k]
        k = max(1, k - 1)
    return [tuple(r) for r in runs]
