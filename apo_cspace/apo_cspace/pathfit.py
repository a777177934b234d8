"""Smooth curves in a feature's parameter space, pinned at the segment's end points (eq. 14).

A segment's coordinates u(t) are modelled on [t0, t1] as

    u(t) = a (1 - s) + b s + sum_{j<=J} c_j sin(j pi s),   s = (t - t0) / (t1 - t0)

where a, b are the pinned start/end values (or fitted when an end is free) and the sine
terms, which vanish at both ends, bend the curve through the observations. The number of
terms J is chosen per coordinate by generalised cross-validation (GCV = n RSS / (n - df)^2),
so a straight slide gets a line and a curved one as many terms as the data support.
"""

import numpy as np

MAX_TERMS = 8


def fit_pinned(t, u, t0, t1, start=None, end=None):
    """Fit u (K, d) observed at times t (K,) on [t0, t1]; returns a callable curve(t) -> (M, d).

    ``start``/``end`` pin the curve's value at t0/t1 (None = fitted from the data).
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    u = u.reshape(len(t), -1) if u.size else u.reshape(0, np.size(start if start is not None else end))
    n, d = u.shape
    span = max(t1 - t0, 1e-12)
    max_terms = int(min(MAX_TERMS, max(0, (n - 1) // 3)))
    pins = [None if start is None else np.asarray(start, dtype=float).reshape(d),
            None if end is None else np.asarray(end, dtype=float).reshape(d)]
    coef = np.zeros((2 + max_terms, d))

    def basis(tt):
        s = np.clip((np.asarray(tt, dtype=float) - t0) / span, 0.0, 1.0)
        return np.stack([1.0 - s, s] + [np.sin(j * np.pi * s) for j in range(1, max_terms + 1)], axis=1)

    for k in (0, 1):
        if pins[k] is not None:
            coef[k] = pins[k]
    if n:
        b = basis(t)
        rhs = u - b[:, :2] @ coef[:2]
        ends = [k for k in (0, 1) if pins[k] is None]
        for j in range(d):
            best = None
            for terms in range(max_terms + 1):
                cols = ends + list(range(2, 2 + terms))
                if not cols:
                    best = best or (np.sum(rhs[:, j] ** 2), cols, np.zeros(0))
                    continue
                if len(cols) >= n:
                    break
                a = b[:, cols]
                sol = np.linalg.lstsq(a, rhs[:, j], rcond=None)[0]
                rss = float(np.sum((rhs[:, j] - a @ sol) ** 2))
                gcv = n * rss / (n - len(cols)) ** 2
                if best is None or gcv < best[0]:
                    best = (gcv, cols, sol)
            if best is None:  # fewer points than free ends: the minimum-norm exact fit
                best = (0.0, ends, np.linalg.lstsq(b[:, ends], rhs[:, j], rcond=None)[0])
            coef[best[1], j] = best[2]
    elif pins[0] is None or pins[1] is None:
        known = pins[0] if pins[0] is not None else pins[1]
        coef[0] = coef[1] = 0.0 if known is None else known

    def curve(tt):
        return basis(np.atleast_1d(tt)) @ coef

    return curve


def fit_on_feature(feature, t, q, t0, t1, start=None, end=None):
    """A smooth path on ``feature`` through observations q (K, 3) at t, pinned at start/end configs.

    The smooth curve is fitted in configuration space (where a demonstrated motion is
    smooth whatever the feature's parametrisation: near the class-3 pole theta(t) is
    not) and each of its points is then mapped to the feature by the metric-nearest
    point, so the result lies on the feature exactly and its parameters u(t) are smooth.
    Returns curve(times) -> (configs (M, 3), params (M, d)).
    """
    from apo_cspace.nearest import nearest_params

    space = fit_pinned(t, q, t0, t1, start, end)
    if feature.dimension == 3:
        return lambda tt: (space(tt), space(tt))
    if feature.dimension == 0:
        anchor = start if start is not None else (end if end is not None else (q[0] if len(q) else None))
        fixed = feature.project(np.asarray(anchor, dtype=float)[None])

        def constant(tt):
            m = len(np.atleast_1d(tt))
            return np.repeat(fixed, m, axis=0), np.zeros((m, 0))

        return constant

    # Facets keep the fitted theta (the paper's in-slice projection, eq. 9-12): at a fixed
    # theta a facet is a line, so only the noise normal to it is removed, and theta, which
    # the fit has already smoothed, is not traded against position. Edges take the
    # metric-nearest point (near the class-3 pole the in-slice point is far off).
    to_params = feature.params if feature.dimension == 2 else nearest_params

    def on_feature(tt):
        u = to_params(feature, space(tt)) if to_params is nearest_params else to_params(space(tt))
        return feature.point(u), u

    return on_feature
