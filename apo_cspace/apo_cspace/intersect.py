"""Transition points: where a path segment on one c-space feature ends and the next begins (paper 4.4).

The closed form comes first: the transition lies on the feature of the union of the two
contact sets (a facet and an edge meet on the edge, an edge and a vertex at the vertex, two
facets on their common edge). When that feature still has free parameters they are chosen
from the neighbouring observations of both segments: each is mapped to the union feature's
parameters and a continuous line in time with a kink at the transition is fitted through
them. The paper's alternating projection is the general method where the union defines no
feature, and a numeric closest-point search between the two features is the last resort.
"""

from dataclasses import dataclass

import numpy as np

from apo_contacts.contacts import format_contact_set, reduce_contacts
from apo_cspace.features import InfeasibleContactSet, feature_for, nearest_branch
from apo_cspace.features.base import as_poses, unwrap_to, wrap
from apo_cspace.nearest import nearest_params
from apo_cspace.numeric import config_distance

AP_TOL = 1e-10  # m: alternating projection stops when the two projections are this close
AP_MAX_CYCLES = 2000
NUMERIC_TOL = 1e-9  # m: the numeric search calls two features met when this close
_LM_STEPS = 200
# Observations per side that place a transition, and the default fit: one line per side in
# time, sharing the value at the transition (the speed often changes there). On the bundled
# synthetic demos (person moving through contact changes; 6 seeds, 132 transitions, true
# features) this gave a median error of 0.24 mm (mean 0.34) against 1.23 mm for the last
# observation, and 0.46 mm vs 2.28 mm at 3x the noise; one straight line through 4 a side
# gave 0.82 mm. (With demos that stop at every contact change, a 2-point line was best.)
FIT_WINDOW = 4


@dataclass
class APResult:
    """Outcome of an alternating projection: the limit, cycles used, and whether it converged."""

    q: np.ndarray  # (3,)
    cycles: int
    converged: bool
    gap: float  # metric distance between the last two projections (m)


def transition_point(
    table,
    feat_a,
    feat_b,
    obs_a,
    obs_b,
    t_a=None,
    t_b=None,
    cache=None,
    cross_check=False,
    tol=AP_TOL,
    max_cycles=AP_MAX_CYCLES,
    fit="kink",
    window=FIT_WINDOW,
    report=True,
):
    """The configuration (3,) where a segment on ``feat_a`` ends and the next on ``feat_b`` starts.

    Parameters
    ----------
    obs_a : (K, 3) ndarray, the last observations of segment a (time order).
    obs_b : (K', 3) ndarray, the first observations of segment b.
    t_a, t_b : optional times of those observations (s); uniform spacing is assumed without them.
    cache : optional FeatureCache for the union feature.
    cross_check : also run the alternating projection next to the closed form (reported in info).
    fit : "kink" (one slope per side, shared value at the transition), "line" (one line in time
        through both sides), "mean" (average of the two sides' means) or "nearest" (the union
        feature's point nearest to the mean of the given configurations: for estimates of the
        transition itself rather than observations).
    window : observations per side used for the fit (the nearest ones); None uses all given.
    report : also give each feature's residual and validity margin at the result in ``info``
        (a check for callers and tests; the model, which checks its path anyway, skips it).

    Returns
    -------
    q : (3,) ndarray, and info : dict with ``method`` ("closed-form", "alternating", "numeric"),
    ``union`` (the reduced union contact set), ``feature`` (its kind or None), ``cycles``,
    ``residual_a`` / ``residual_b`` (max |g| on each feature, m), ``validity_a`` / ``validity_b``
    (margins, m; with ``report``) and, for the numeric method, ``gap`` (distance between the features, m).
    """
    obs_a, obs_b = np.asarray(obs_a, dtype=float).reshape(-1, 3), np.asarray(obs_b, dtype=float).reshape(-1, 3)
    if not len(obs_a) and not len(obs_b):
        raise ValueError("transition_point needs at least one observation of either segment")
    ta, tb, t_star = _times(len(obs_a), len(obs_b), t_a, t_b)
    if window is not None:
        obs_a, ta, obs_b, tb = obs_a[-window:], ta[-window:], obs_b[:window], tb[:window]
    q_ref = fit_at_transition(ta, obs_a, tb, obs_b, t_star, fit)
    union = reduce_contacts(feat_a.contacts | feat_b.contacts, table)
    info = {"union": format_contact_set(union), "feature": None, "cycles": 0}
    feat_u = _union_feature(table, union, feat_a, feat_b, cache)
    if feat_u is not None and feat_u.alternatives:
        feat_u = nearest_branch(feat_u, np.concatenate([obs_a, obs_b]))
    if feat_u is not None:
        q = _on_feature(feat_u, ta, obs_a, tb, obs_b, t_star, q_ref, fit)
        info.update(method="closed-form", feature=feat_u.kind)
        if cross_check:
            ap = alternating_projection(feat_a, feat_b, q_ref, tol, max_cycles)
            off = float(config_distance(ap.q, feat_u.project(ap.q), table.m_radius)[0])
            info["cross_check"] = {"cycles": ap.cycles, "converged": ap.converged, "distance_to_union": off}
    else:
        ap = alternating_projection(feat_a, feat_b, q_ref, tol, max_cycles)
        info["cycles"] = ap.cycles
        if ap.converged:
            q = ap.q
            info["method"] = "alternating"
        else:
            q, gap = closest_points(feat_a, feat_b, ap.q)
            info.update(method="numeric", gap=gap)
    q = np.asarray(q, dtype=float).reshape(3)
    for name, feat in (("a", feat_a), ("b", feat_b)) if report else ():
        r = feat.residual(q)
        info[f"residual_{name}"] = float(np.max(np.abs(r))) if r.size else 0.0
        info[f"validity_{name}"] = float(feat.validity(q[None, :])[0])
    return q, info


def _times(ka, kb, t_a, t_b):
    if t_a is None or t_b is None:
        ta, tb = np.arange(-ka, 0, dtype=float), np.arange(0, kb, dtype=float)
        return ta, tb, (-0.5 if ka and kb else (-1.0 if ka else 0.0))
    ta, tb = np.asarray(t_a, dtype=float).reshape(-1), np.asarray(t_b, dtype=float).reshape(-1)
    if not len(ta) or not len(tb):
        return ta, tb, float(ta[-1] if len(ta) else tb[0])
    return ta, tb, 0.5 * (ta[-1] + tb[0])


def fit_at_transition(ta, ya, tb, yb, t_star, fit="kink"):
    """Value (d,) at t_star of a line in time through ya (Ka, d) then yb (Kb, d).

    ``fit="kink"``: with at least two samples on each side the two slopes are independent
    (for motions that change speed at the transition); otherwise one line. ``"mean"``: the
    average of the two sides' means. One sample: that sample.
    """
    ya, yb = np.atleast_2d(ya), np.atleast_2d(yb)
    if fit in ("mean", "nearest"):  # np.mean's values, without its overhead (one pose a side here)
        if len(ya) and len(yb):
            return 0.5 * (np.add.reduce(ya, axis=0) / len(ya) + np.add.reduce(yb, axis=0) / len(yb))
        y = ya if len(ya) else yb
        return np.add.reduce(y, axis=0) / len(y)
    y = np.concatenate([ya, yb])
    dt = np.concatenate([ta, tb]) - t_star
    if fit == "kink" and len(ya) >= 2 and len(yb) >= 2:
        side = np.r_[np.ones(len(ya)), np.zeros(len(yb))]
        x = np.column_stack([np.ones(len(y)), dt * side, dt * (1 - side)])
    elif len(y) >= 2 and np.ptp(dt) > 0:
        x = np.column_stack([np.ones(len(y)), dt])
    else:
        return y.mean(axis=0)
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    return coef[0]


def _union_feature(table, union, feat_a, feat_b, cache):
    if union == feat_a.contacts:
        return feat_a
    if union == feat_b.contacts:
        return feat_b
    try:
        return cache.get(union) if cache is not None else feature_for(table, union)
    except InfeasibleContactSet:
        return None


def _on_feature(feat, ta, obs_a, tb, obs_b, t_star, q_ref, fit):
    """The union feature's point at the transition, its free parameters fitted from both sides."""
    if feat.dimension == 0:
        return feat.project(q_ref)[0]
    if feat.dimension == 3:
        return q_ref
    if fit == "nearest":  # edges: the metric-nearest parameter (theta alone is poor near a pole)
        u = (nearest_params(feat, q_ref[None]) if feat.dimension == 1 else feat.params(q_ref[None]))[0]
    else:
        u = fit_at_transition(ta, feat.params(obs_a), tb, feat.params(obs_b), t_star, fit)
    q = feat.point(u[None, :])
    if feat.dimension == 1:
        clamped = _clamp_to_valid(feat, u, q)
        if clamped[0] != u[0]:
            q = feat.point(clamped[None, :])
    q = q[0]
    q[2] = unwrap_to(q[2], q_ref[2])
    return q


def _clamp_to_valid(feat, u, q=None):
    """A 1-D parameter moved to the nearest end of the feature's valid intervals when outside them.

    Noise can place the fitted transition just past the end of the union edge's valid part
    (typically where the edge ends at a vertex); the true transition lies inside it.
    ``q`` = feat.point(u[None, :]) when the caller has it.
    """
    x = float(u[0])
    if feat.margin_on(feat.point(u[None, :]) if q is None else q)[0] >= 0:  # inside: no need for the intervals
        return u
    best, best_d = x, np.inf
    periodic = feat.param_names == ("theta",)
    for lo, hi in feat.valid_intervals_near(x):  # the intervals that can hold the answer
        if periodic:  # intervals are given on one 2 pi branch; shift them next to x
            k = np.round((x - 0.5 * (lo + hi)) / (2 * np.pi))
            lo, hi = lo + 2 * np.pi * k, hi + 2 * np.pi * k
        if lo <= x <= hi:
            return u
        y = lo if x < lo else hi
        if abs(y - x) < best_d:
            best, best_d = y, abs(y - x)
    return np.array([best])


def alternating_projection(feat_a, feat_b, q0, tol=AP_TOL, max_cycles=AP_MAX_CYCLES):
    """Paper 4.4 steps 1-3: project onto a, then b, until the two projections are within tol.

    Stops early (not converged) when the iterate no longer moves but the gap stays open,
    which is what happens when the features do not meet in the start's theta-slice.
    """
    rho = feat_a.rho
    q = as_poses(q0)[:1].copy()
    gap = np.inf
    for k in range(1, max_cycles + 1):
        qa = feat_a.project(q)
        qb = feat_b.project(qa)
        gap = float(config_distance(qa, qb, rho)[0])
        moved = float(config_distance(qb, q, rho)[0])
        q = qb
        if gap < tol:
            return APResult(q[0], k, True, gap)
        if moved < 1e-3 * tol:
            return APResult(q[0], k, False, gap)
    return APResult(q[0], max_cycles, False, gap)


def closest_points(feat_a, feat_b, q0):
    """Midpoint (3,) of the nearest pair of points of two features near q0, and their distance (m).

    Levenberg-Marquardt over both features' parameters in the metric dx^2 + dy^2 + (rho dtheta)^2.
    """
    q0 = as_poses(q0)[0]
    rho = feat_a.rho
    w = np.array([1.0, 1.0, rho])
    da = feat_a.n_params
    u = np.concatenate([feat_a.params(q0[None])[0], feat_b.params(q0[None])[0]])

    def points(v):
        qa = _point_near(feat_a, v[:da], q0)
        qb = _point_near(feat_b, v[da:], q0)
        return qa, qb

    def resid(v):
        qa, qb = points(v)
        d = qa - qb
        d[2] = wrap(d[2])
        return w * d

    r = resid(u)
    lam = 1e-6
    for _ in range(_LM_STEPS):
        if not len(u):
            break
        h = 1e-7 * (1.0 + np.abs(u))
        jac = np.column_stack([(resid(u + h[i] * np.eye(len(u))[i]) - r) / h[i] for i in range(len(u))])
        jtj, g = jac.T @ jac, jac.T @ r
        step = -np.linalg.solve(jtj + lam * np.diag(np.diag(jtj) + 1e-12), g)
        r_new = resid(u + step)
        if r_new @ r_new < r @ r:
            u, r, lam = u + step, r_new, max(lam / 3, 1e-12)
            if np.max(np.abs(step)) < 1e-14 * (1.0 + np.max(np.abs(u))):
                break
        else:
            lam *= 4
            if lam > 1e12:
                break
    qa, qb = points(u)
    qb[2] = unwrap_to(qb[2], qa[2])
    return 0.5 * (qa + qb), float(np.linalg.norm(r))


def _point_near(feat, u, ref):
    if feat.dimension == 0:
        return feat.project(ref[None])[0]
    q = feat.point(np.asarray(u, dtype=float)[None, :])[0]
    q[2] = unwrap_to(q[2], ref[2])
    return q
