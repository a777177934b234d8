"""Smooth curves in a feature's parameter space, pinned at the segment's end points (eq. 14).

A segment's parameters u(t) are modelled on [t0, t1] as

    u(t) = a (1 - s) + b s + sum_j c_j sin(j pi s),   s = (t - t0) / (t1 - t0)

where a, b are the pinned start/end parameters (or fitted when an end is free) and the
sine terms, which vanish at both ends, bend the curve through the projected observations.
A curvature penalty (ridge on (j pi)^2 c_j) keeps it smooth; the number of terms grows
with the number of observations. Least squares, one small solve per parameter.
"""

import numpy as np

MAX_TERMS = 8


def fit_pinned(t, u, t0, t1, start=None, end=None, smooth=1e-3, weights=None):
    """Fit u (K, d) observed at times t (K,) on [t0, t1]; returns a callable curve(t) -> (M, d).

    ``start``/``end`` pin the curve's value at t0/t1 (None = fitted from the data).
    ``weights`` (K,) or (K, d) scale each point's residual (e.g. by how far the feature
    moves per unit of the parameter there), normalised to mean 1 per column.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    u = u.reshape(len(t), -1) if u.size else u.reshape(0, np.size(start if start is not None else end))
    d = u.shape[1]
    span = max(t1 - t0, 1e-12)
    w = np.ones(len(t)) if weights is None else np.asarray(weights, dtype=float)
    if w.size:
        w = w / np.maximum(np.mean(w, axis=0), 1e-300)
    n_terms = int(min(MAX_TERMS, max(0, (len(t) - 1) // 3)))
    pin_a = None if start is None else np.asarray(start, dtype=float).reshape(d)
    pin_b = None if end is None else np.asarray(end, dtype=float).reshape(d)
    coef = np.zeros((2 + n_terms, d))

    def basis(tt):
        s = np.clip((np.asarray(tt, dtype=float) - t0) / span, 0.0, 1.0)
        cols = [1.0 - s, s] + [np.sin(j * np.pi * s) for j in range(1, n_terms + 1)]
        return np.stack(cols, axis=1)

    if len(t):
        b = basis(t)
        free_cols = [k for k in range(2 + n_terms) if not ((k == 0 and pin_a is not None) or (k == 1 and pin_b is not None))]
        rhs = u.copy()
        if pin_a is not None:
            rhs -= b[:, :1] * pin_a[None, :]
        if pin_b is not None:
            rhs -= b[:, 1:2] * pin_b[None, :]
        reg = np.diag([0.0 if k < 2 else smooth * len(t) * (k - 1) ** 4 for k in free_cols]) + 1e-12 * np.eye(len(free_cols))
        wk = w.reshape(len(t), -1)
        for j in range(d):
            wj = wk[:, j if wk.shape[1] > 1 else 0]
            a = b[:, free_cols] * wj[:, None]
            coef[free_cols, j] = np.linalg.solve(a.T @ a + reg, a.T @ (rhs[:, j] * wj))
    if pin_a is not None:
        coef[0] = pin_a
    if pin_b is not None:
        coef[1] = pin_b
    if len(t) == 0:
        coef[0] = pin_a if pin_a is not None else (pin_b if pin_b is not None else 0.0)
        coef[1] = pin_b if pin_b is not None else coef[0]

    def curve(tt):
        return basis(np.atleast_1d(tt)) @ coef

    return curve


def fit_on_feature(feature, t, q, t0, t1, start=None, end=None, smooth=1e-3):
    """A smooth path on ``feature`` through observations q (K, 3) at t, pinned at start/end configs.

    The smooth curve is fitted in configuration space (where a demonstrated motion is
    smooth whatever the feature's parametrisation: near the class-3 pole theta(t) is
    not) and each of its points is then mapped to the feature by the metric-nearest
    point, so the result lies on the feature exactly and its parameters u(t) are smooth.
    Returns curve(times) -> (configs (M, 3), params (M, d)).
    """
    from apo_cspace.nearest import nearest_params

    space = fit_pinned(t, q, t0, t1, start, end, smooth=smooth)
    if feature.dimension == 3:
        return lambda tt: (space(tt), space(tt))
    if feature.dimension == 0:
        anchor = start if start is not None else (end if end is not None else (q[0] if len(q) else None))
        fixed = feature.project(np.asarray(anchor, dtype=float)[None])

        def constant(tt):
            m = len(np.atleast_1d(tt))
            return np.repeat(fixed, m, axis=0), np.zeros((m, 0))

        return constant

    def on_feature(tt):
        u = nearest_params(feature, space(tt))
        return feature.point(u), u

    return on_feature
