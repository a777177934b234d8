"""Scalar root finding in theta for c-space vertices: grid brackets, bisection, double roots."""

import numpy as np

BISECT_STEPS = 20  # bracket width 0.5 deg / 2^20 ~ 1e-8 rad, then secant steps
SECANT_STEPS = 3
DERIVATIVE_STEP = 1e-6  # rad, central differences for f' at double roots
LEVEL = 5  # at most this many bisection steps replayed per batched evaluation
BATCH_POINTS = 256  # midpoints per evaluation: fewer, deeper levels when there are few brackets
WALK_MAX = 8  # brackets up to this many descend their trees in plain Python


def dyadic_bisect(g, a, b, ga, gb, go_left, steps):
    """``steps`` bisection steps on brackets [a, b] (arrays), g evaluated once per few steps.

    Each step halves a bracket at mid = 0.5 * (a + b) and keeps [a, mid] where
    ``go_left(g(mid), ga, gb)``, else [mid, b]. The midpoints the next LEVEL steps can visit
    are the dyadic points of the bracket, computed by the same midpoint formula, so one call of
    g on all of them replays those steps exactly: the same brackets as step-by-step bisection
    with a few calls instead of one per step (up to LEVEL steps a call while the brackets'
    midpoints number at most BATCH_POINTS). Returns (a, b, ga, gb).
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    ga, gb = np.array(ga), np.array(gb)
    rows = np.arange(len(a))
    depth = max(1, min(LEVEL, int(np.log2(BATCH_POINTS / max(len(a), 1) + 1))))
    if depth == 1:  # many brackets: plain steps (no tree to build)
        for _ in range(steps):
            mid = 0.5 * (a + b)
            gm = np.asarray(g(mid))
            left = go_left(gm, ga, gb)
            b, gb = np.where(left, mid, b), np.where(left, gm, gb)
            a, ga = np.where(left, a, mid), np.where(left, ga, gm)
        return a, b, ga, gb
    while steps > 0 and len(a):
        level = min(depth, steps)
        m = 1 << level
        pts = np.empty((len(a), m + 1))
        pts[:, 0], pts[:, m] = a, b
        for k in range(1, level + 1):  # one tree level of midpoints at a time: slots h, 3h, 5h, ...
            h = m >> k
            pts[:, h:m:2 * h] = 0.5 * (pts[:, 0 : m - h : 2 * h] + pts[:, 2 * h : m + 1 : 2 * h])
        vals = np.asarray(g(pts[:, 1:m].ravel())).reshape(len(a), m - 1)
        vals = np.concatenate([ga[:, None], vals, gb[:, None]], axis=1).astype(vals.dtype)
        # go_left of every node of the tree at once, then descend by node index alone
        t_lo, t_mid, t_hi = _tree(level)
        left = go_left(vals[:, t_mid], vals[:, t_lo], vals[:, t_hi])
        ends = np.array(_walk(left.tolist(), level) if len(a) <= WALK_MAX else _descend(left, level))
        (a, b), (ga, gb) = pts[rows, ends], vals[rows, ends]  # ends (2, R): the kept slots lo, hi
        steps -= level
    return a, b, ga, gb


def _descend(left, level):
    """Slots (lo, hi) of the bracket each row keeps after ``level`` steps, from go_left at every
    node of its tree (left (R, 2^level - 1), heap order)."""
    t_lo, t_mid, t_hi = _tree(level)
    rows = np.arange(len(left))
    node = np.zeros(len(left), dtype=int)
    for _ in range(level - 1):
        node = 2 * node + np.where(left[rows, node], 1, 2)
    keep = left[rows, node]
    return np.where(keep, t_lo[node], t_mid[node]), np.where(keep, t_mid[node], t_hi[node])


def _walk(left, level):
    """_descend in plain Python on left as lists: on a few brackets the walk costs less than
    numpy's per-call overhead at every level."""
    los, his = [], []
    for row in left:
        lo, hi, node = 0, 1 << level, 0
        for _ in range(level):
            mid = (lo + hi) >> 1
            if row[node]:
                hi, node = mid, 2 * node + 1
            else:
                lo, node = mid, 2 * node + 2
        los.append(lo)
        his.append(hi)
    return los, his


_TREES = {}


def _tree(level):
    """Slot indices (lo, mid, hi) of the 2^level - 1 bisection nodes over slots 0..2^level, in
    heap order (node i's halves are nodes 2 i + 1 = [lo, mid] and 2 i + 2 = [mid, hi])."""
    hit = _TREES.get(level)
    if hit is None:
        nodes = [(0, 1 << level)]
        for i in range((1 << (level - 1)) - 1):
            lo, hi = nodes[i]
            mid = (lo + hi) // 2
            nodes += [(lo, mid), (mid, hi)]
        lo, hi = np.array(nodes).T
        hit = _TREES[level] = (lo, (lo + hi) // 2, hi)
    return hit


def _sign_change_left(gm, ga, gb):
    return np.sign(gm) * np.sign(ga) <= 0


def bracketed_roots(f, grid, fg):
    """Roots of a scalar function of theta bracketed by sign changes on the grid."""
    k = np.flatnonzero(np.sign(fg[:-1]) * np.sign(fg[1:]) <= 0)
    if not len(k):
        return np.zeros(0)
    return bisect(f, grid[k].copy(), grid[k + 1].copy(), fg[k].copy(), fg[k + 1].copy())


def bisect(f, lo, hi, flo, fhi):
    """Vectorized bisection on brackets [lo, hi] with sign(f(lo)) != sign(f(hi)), then secant steps."""
    lo, hi, flo, fhi = dyadic_bisect(f, lo, hi, flo, fhi, _sign_change_left, BISECT_STEPS)
    x0, f0, x1, f1 = lo, flo, hi, fhi
    for _ in range(SECANT_STEPS):  # the bracket is tiny and the function smooth: secant converges fast
        den = f1 - f0
        ok = np.abs(den) > 0
        x2 = np.where(ok, x1 - f1 * (x1 - x0) / np.where(ok, den, 1.0), x1)
        x2 = np.clip(x2, lo, hi)
        x0, f0, x1, f1 = x1, f1, x2, f(x2)
    return x1


def tangent_roots(f, grid, fg):
    """Roots the grid misses: a double root, or two roots inside one grid cell.

    At each local minimum of |f| without a sign change, f' = 0 is found by bisection; that
    point is the root when f vanishes there, and splits the cell into two sign-change
    brackets when f has the other sign there. Returns candidates: the caller checks f = 0.
    """
    a = np.abs(fg)
    same = (np.sign(fg[:-2]) == np.sign(fg[1:-1])) & (np.sign(fg[1:-1]) == np.sign(fg[2:]))  # no sign change near
    k = np.flatnonzero((a[1:-1] < a[:-2]) & (a[1:-1] <= a[2:]) & same) + 1
    if not len(k):
        return np.zeros(0)
    step = DERIVATIVE_STEP

    def df(th):
        return (f(th + step) - f(th - step)) / (2 * step)

    lo, hi = grid[k - 1].copy(), grid[k + 1].copy()
    lo, hi, _, _ = dyadic_bisect(df, lo, hi, df(lo), np.zeros(len(lo)), _sign_change_left, 2 * BISECT_STEPS)
    tip = 0.5 * (lo + hi)
    ftip = f(tip)
    split = np.sign(ftip) * np.sign(fg[k]) < 0
    out = [tip[~split]]
    if np.any(split):
        kk, t, ft = k[split], tip[split], ftip[split]
        out.append(bisect(f, grid[kk - 1].copy(), t.copy(), fg[kk - 1].copy(), ft.copy()))
        out.append(bisect(f, t.copy(), grid[kk + 1].copy(), ft.copy(), fg[kk + 1].copy()))
    return np.concatenate(out)
