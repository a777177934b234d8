"""Smooth curves in a feature's parameter space, pinned at the segment's end points (eq. 14).

A segment's coordinates u(t) are modelled on [t0, t1] as

    u(t) = a (1 - s) + b s + s (1 - s) sum_{j<J} c_j P_j(2 s - 1),   s = (t - t0) / (t1 - t0)

where a, b are the pinned start/end values (or fitted when an end is free), P_j are Legendre
polynomials, and the bubble terms, which vanish at both ends, bend the curve through the
observations. A polynomial basis rather than a sine series: demonstrated motions are
minimum-jerk-like (low-degree polynomials in time), which sines need two or three terms
for where polynomials need one or two (on the bundled demos at 64 frames the corrected
error fell by 5-15%). The number of terms J is chosen per coordinate by generalised
cross-validation (GCV = n RSS / (n - df)^2), so a straight slide gets a line and a curved
one as many terms as the data support.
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
        return _basis(tt, t0, span, max_terms)

    for k in (0, 1):
        if pins[k] is not None:
            coef[k] = pins[k]
    chosen = [0] * d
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
            chosen[j] = sum(1 for c in best[1] if c >= 2)
    elif pins[0] is None or pins[1] is None:
        known = pins[0] if pins[0] is not None else pins[1]
        coef[0] = coef[1] = 0.0 if known is None else known

    def curve(tt):
        return basis(np.atleast_1d(tt)) @ coef

    curve.terms = chosen  # bubble terms chosen per coordinate (GCV)
    return curve


def _basis(tt, t0, span, terms):
    """(M, 2 + terms): the two end-point hats, then the bubbles s (1 - s) P_j(2 s - 1)."""
    s = np.clip((np.asarray(tt, dtype=float) - t0) / span, 0.0, 1.0)
    bubbles = np.polynomial.legendre.legvander(2 * s - 1, max(terms - 1, 0))[:, :terms]
    return np.column_stack([1.0 - s, s, (s * (1 - s))[:, None] * bubbles])


def fit_chain(pieces, fixed=None):
    """End points of consecutive curves fitted jointly: each piece ends where the next starts.

    ``pieces`` is a list of (t (K,), u (K, d), t0, t1, terms (d,)): a piece's observations, its
    time span and the bubble terms per coordinate (as fit_pinned's GCV chose them for it alone).
    The curves are those of fit_pinned, piece k running from end point k to end point k + 1;
    all of them are fitted in one least-squares problem per coordinate, so an end point shared
    by a short and a long piece is placed by the data of both (weighted by how many frames each
    has) rather than by either piece's extrapolation. ``fixed`` maps end point indices to known
    values (d,). Returns the end points (len(pieces) + 1, d).
    """
    fixed = fixed or {}
    d = next(np.shape(u)[1] for _, u, *_ in pieces)
    m = len(pieces) + 1
    out = np.zeros((m, d))
    for k, v in fixed.items():
        out[k] = np.asarray(v, dtype=float).reshape(d)
    free = [k for k in range(m) if k not in fixed]
    col = {k: c for c, k in enumerate(free)}
    for j in range(d):
        n_cols = len(free) + sum(int(p[4][j]) for p in pieces)
        rows, rhs = [], []
        start = len(free)
        for k, (t, u, t0, t1, terms) in enumerate(pieces):
            t = np.asarray(t, dtype=float)
            if not len(t):
                start += int(terms[j])
                continue
            b = _basis(t, t0, max(t1 - t0, 1e-12), int(terms[j]))
            a = np.zeros((len(t), n_cols))
            y = np.asarray(u, dtype=float)[:, j].copy()
            for e, kk in ((0, k), (1, k + 1)):
                if kk in col:
                    a[:, col[kk]] = b[:, e]
                else:
                    y -= b[:, e] * out[kk, j]
            a[:, start : start + int(terms[j])] = b[:, 2:]
            start += int(terms[j])
            rows.append(a)
            rhs.append(y)
        if free and rows:
            sol = np.linalg.lstsq(np.concatenate(rows), np.concatenate(rhs), rcond=None)[0]
            for k in free:
                out[k, j] = sol[col[k]]
    return out


def fit_on_feature(feature, t, q, t0, t1, start=None, end=None):
    """A smooth path on ``feature`` through observations q (K, 3) at t, pinned at start/end configs.

    The smooth curve is fitted in configuration space (where a demonstrated motion is
    smooth whatever the feature's parametrisation: near the class-3 pole theta(t) is
    not) and each of its points is then mapped to the feature by the metric-nearest
    point, so the result lies on the feature exactly and its parameters u(t) are smooth.
    Returns curve(times) -> (configs (M, 3), params (M, d)); ``curve.terms`` are the bubble
    terms chosen per configuration coordinate.
    """
    space = fit_pinned(t, q, t0, t1, start, end)
    curve = _on_feature(feature, space, q, start, end)
    curve.terms = space.terms
    return curve


def _on_feature(feature, space, q, start, end):
    from apo_cspace.nearest import nearest_params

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
