"""Selection projections onto many features at once (one array pass per feature class).

Selection projects each observation onto every candidate set of its neighbourhood: about a
hundred small features per log, each with a few dozen poses. Projecting them one feature at a
time is mostly Python call overhead, so ``project_many`` stacks the coefficients of all features
of one class (facet rows, edge rows, vertex candidates, perimeter maps, applicability
intervals), gathers them per entry and does each step of the math once for all entries.

The results are those of the per-feature calls (select.project_set's choice: the metric-nearest
point on edges, the paper's in-slice projection on facets, the nearest candidate of a vertex),
up to floating-point rounding; Gauss-Newton on edges stops per feature where the per-feature
iteration stops.
"""

import numpy as np

from apo_cspace.features.base import trig, wrap
from apo_cspace.features.edges import DET_FLOOR, FixedThetaLine, ThetaEdge
from apo_cspace.features.facets import Facet
from apo_cspace.features.free import FreeSpace
from apo_cspace.features.vertex import Vertex
from apo_cspace.nearest import ITERATIONS, MAX_THETA_STEP, nearest

_STOP = 1e-10  # Gauss-Newton stops on a feature once its largest step is below this (nearest.py)


def project_many(feats, q, owner):
    """Selection projections of entries q (N, 3), entry k onto feats[owner[k]].

    ``owner`` (N,) must be sorted (entries of one feature contiguous). Returns the projected
    configurations (N, 3) and their validity margins (N,) (Feature.margin_on).
    """
    q = np.asarray(q, dtype=float).reshape(-1, 3)
    owner = np.asarray(owner, dtype=int)
    out = np.empty_like(q)
    margin = np.empty(len(q))
    kinds = {}
    for s, f in enumerate(feats):
        kinds.setdefault(_group(f), []).append(s)
    for kind, sets in kinds.items():
        sets = np.asarray(sets)
        take = np.flatnonzero(np.isin(owner, sets))
        if not len(take):
            continue
        local = np.searchsorted(sets, owner[take])  # index into this group's features
        group = [feats[s] for s in sets]
        qk = q[take]
        if kind == "free":
            out[take], margin[take] = qk, np.inf
            continue
        if kind == "facet":
            out[take] = _facet_project(group, local, qk)
        elif kind == "theta-edge":
            out[take] = _theta_edge_nearest(group, local, qk)
        elif kind == "line":
            out[take] = _line_nearest(group, local, qk)
        elif kind == "vertex":
            out[take] = _vertex_project(group, local, qk)
        else:  # a feature class without a stacked form: one call per feature
            for j, f in enumerate(group):
                rows = take[local == j]
                out[rows] = nearest(f, q[rows]) if f.dimension == 1 else f.project(q[rows])
        margin[take] = margins_many(group, local, out[take])
    return out, margin


def _group(f):
    for cls, kind in ((FreeSpace, "free"), (Facet, "facet"), (ThetaEdge, "theta-edge"),
                      (FixedThetaLine, "line"), (Vertex, "vertex")):
        if type(f) is cls:
            return kind
    return ("other", type(f))


_trig = trig


def _facet_project(feats, local, q):
    """Facet.project (eq. 11 then eq. 7-8, theta kept) with per-entry coefficients."""
    n = np.array([f._n for f in feats])[local]
    e = np.array([f._e for f in feats])[local]
    k = np.array([f._k for f in feats])[local]
    fo = np.array([f._f for f in feats])[local]
    tr = _trig(q[:, 2])
    ev = np.einsum("nj,njk->nk", tr, e)
    fv = np.einsum("nj,nj->n", tr, fo)
    p = np.sum(ev * q[:, :2], axis=1) + fv
    nv = np.einsum("nj,njk->nk", tr, n)
    d = np.einsum("nj,nj->n", tr, k)
    t = d[:, None] * nv + (p - fv)[:, None] * ev
    return np.column_stack([t, q[:, 2]])


def _gauss_newton(step, u, local, n_feats):
    """Scalar Gauss-Newton u += step(u, active) for ITERATIONS steps; a feature stops once its
    largest step is below _STOP (as nearest._nearest_on_curve does for one feature)."""
    active = np.ones(n_feats, dtype=bool)
    starts = np.r_[0, np.flatnonzero(np.diff(local)) + 1]
    ids = local[starts]
    for _ in range(ITERATIONS):
        live = active[local]
        delta = np.where(live, step(u), 0.0)
        u = u + delta
        big = np.maximum.reduceat(np.abs(delta), starts)
        active[ids[big < _STOP]] = False
        if not active.any():
            break
    return u


def _weighted_step(r, jw, limit):
    delta = -np.sum(jw * r, axis=1) / (np.sum(jw * jw, axis=1) + 1e-12)
    delta = np.clip(delta, -limit, limit)
    return np.where(np.isfinite(delta), delta, 0.0)


def _theta_edge_nearest(feats, local, q):
    """nearest() on ThetaEdges: Gauss-Newton on theta with the analytic tangent."""
    rows_n = np.array([f._rows_n for f in feats])[local]  # (N, 2, 3, 2)
    rows_k = np.array([f._rows_k for f in feats])[local]  # (N, 2, 3)
    w = np.array([1.0, 1.0, feats[0].table.m_radius])

    def solve(n, det, b):
        return np.stack([(b[:, 0] * n[:, 1, 1] - b[:, 1] * n[:, 0, 1]) / det,
                         (n[:, 0, 0] * b[:, 1] - n[:, 1, 0] * b[:, 0]) / det], axis=1)

    def rows(theta):
        tr = _trig(theta)
        n = np.einsum("nj,nrjk->nrk", tr, rows_n)
        det = n[:, 0, 0] * n[:, 1, 1] - n[:, 0, 1] * n[:, 1, 0]
        det = np.where(np.abs(det) < DET_FLOOR, np.where(det < 0, -DET_FLOOR, DET_FLOOR), det)
        return tr, n, det, np.einsum("nj,nrj->nr", tr, rows_k)

    def step(theta):
        tr, n, det, d = rows(theta)
        dtr = np.stack([np.zeros_like(theta), -tr[:, 2], tr[:, 1]], axis=1)
        dn = np.einsum("nj,nrjk->nrk", dtr, rows_n)
        dd = np.einsum("nj,nrj->nr", dtr, rows_k)
        t = solve(n, det, d)
        dt = solve(n, det, dd - np.einsum("nrk,nk->nr", dn, t))
        r = np.column_stack([(t - q[:, :2]) * w[:2], wrap(theta - q[:, 2]) * w[2]])
        jw = np.column_stack([dt * w[:2], np.full(len(theta), w[2])])
        return _weighted_step(r, jw, MAX_THETA_STEP)

    theta = _gauss_newton(step, q[:, 2].copy(), local, len(feats))
    _, n, det, d = rows(theta)
    return np.column_stack([solve(n, det, d), theta])


def _line_nearest(feats, local, q):
    """nearest() on FixedThetaLines: Gauss-Newton on p (one step reaches the foot point)."""
    n = np.array([f._n for f in feats])[local]
    e = np.array([f._e for f in feats])[local]
    d = np.array([f._d for f in feats])[local]
    fo = np.array([f._f for f in feats])[local]
    theta = np.array([f.theta for f in feats])[local]
    rho = feats[0].table.m_radius
    jw = np.column_stack([e, np.zeros(len(q))])

    def point(p):
        return d[:, None] * n + (p - fo)[:, None] * e

    def step(p):
        r = np.column_stack([point(p) - q[:, :2], wrap(theta - q[:, 2]) * rho])
        return _weighted_step(r, jw, np.inf)

    p = _gauss_newton(step, np.sum(q[:, :2] * e, axis=1) + fo, local, len(feats))
    return np.column_stack([point(p), theta])


def _vertex_project(feats, local, q):
    """Vertex.project: the nearest candidate, theta on the pose's 2 pi branch."""
    kmax = max(len(f.candidates) for f in feats)
    # pad with copies of the first candidate: a tie resolves to the earlier, real one
    cand = np.array([np.r_[f.candidates, np.repeat(f.candidates[:1], kmax - len(f.candidates), axis=0)]
                     for f in feats])[local]  # (N, K, 3)
    rho = feats[0].rho
    dth = wrap(q[:, None, 2] - cand[:, :, 2])
    d2 = (q[:, None, 0] - cand[:, :, 0]) ** 2 + (q[:, None, 1] - cand[:, :, 1]) ** 2 + (rho * dth) ** 2
    k = np.argmin(d2, axis=1)
    rows = np.arange(len(q))
    out = cand[rows, k].copy()
    out[:, 2] = q[:, 2] - dth[rows, k]
    return out


def margins_many(feats, local, q):
    """Feature.margin_on for entries q (N, 3), entry k on feats[local[k]]."""
    pmax = max(len(f._pl) for f in feats)
    amax = max(len(f._centre) for f in feats)
    theta = q[:, 2]
    out = np.full(len(q), np.inf)
    if pmax:
        pe = np.zeros((len(feats), pmax, 3, 2))
        pf = np.zeros((len(feats), pmax, 3))
        pl = np.zeros((len(feats), pmax))
        has = np.zeros((len(feats), pmax), dtype=bool)
        for s, f in enumerate(feats):
            m = len(f._pl)
            pe[s, :m], pf[s, :m], pl[s, :m], has[s, :m] = f._pe, f._pf, f._pl, True
        tr = _trig(theta)
        e = np.einsum("nj,npjk->npk", tr, pe[local])
        p = np.einsum("npk,nk->np", e, q[:, :2]) + np.einsum("nj,npj->np", tr, pf[local])
        m = np.min(np.where(has[local], np.minimum(p, pl[local] - p), np.inf), axis=1)
        out = np.where(np.isnan(m), -np.inf, m)
    if amax:
        centre = np.zeros((len(feats), amax))
        half = np.full((len(feats), amax), np.inf)  # padding: never the smallest distance
        for s, f in enumerate(feats):
            centre[s, : len(f._centre)], half[s, : len(f._half)] = f._centre, f._half
        off = np.abs(wrap(theta[:, None] - centre[local]))
        out = np.minimum(out, feats[0].rho * np.min(half[local] - off, axis=1))
    return out
