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

The candidates of one end condition (terms = 0 .. J) have nested columns, so a single QR of
the widest design gives all of their solutions and residuals at once (_nested_candidates);
a zero-slope end is eliminated through its condition first, which keeps the nesting.
"""

import math

import numpy as np

MAX_TERMS = 8


def fit_pinned(t, u, t0, t1, start=None, end=None, rest="auto", noise=None):
    """Fit u (K, d) observed at times t (K,) on [t0, t1]; returns a callable curve(t) -> (M, d).

    ``start``/``end`` pin the curve's value at t0/t1 (None = fitted from the data).

    ``rest`` says whether a free end may be held at rest: a demonstration starts and ends
    with the part still, and a free end fitted with that condition has a fraction of the
    variance of a free-slope one (the slope no longer levers the end point on the noise of
    the last frames). "auto" (default): per coordinate and free end, rest is the prior,
    kept unless the data reject it at REST_ALPHA (_choose) -- so an end that the data show
    moving keeps its slope. True: always at rest (zero slope); False: never (the plain
    free-end fit); a pair gives the rule of each end (start, end). Pinned ends are never
    constrained. ``curve.rest`` is (start at rest, end at rest) per coordinate.

    ``noise`` = (variance (d,), degrees of freedom): the observation noise per coordinate
    estimated from more data than this segment (pooled_noise of the demonstration's
    segments). With it the models are compared by the small-sample-corrected Akaike
    criterion with that variance (_choose_known) rather than by this fit's own residual,
    which on a short segment is itself noisy (a free fit that happens to follow the noise
    closely rejected true rests). ``curve.rss`` and ``curve.df`` (per coordinate) are the
    chosen fit's residual sum of squares and degrees of freedom, for pooling.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    u = u.reshape(len(t), -1) if u.size else u.reshape(0, np.size(start if start is not None else end))
    n, d = u.shape
    span = max(t1 - t0, 1e-12)
    pins = [None if start is None else np.asarray(start, dtype=float).reshape(d),
            None if end is None else np.asarray(end, dtype=float).reshape(d)]
    # about three observations per term; with both ends pinned the ends cost none, so a
    # segment of 2-3 frames between two transitions may still bend (a corner pivot of 3 frames
    # between two flush runs turns away from the flush angle and back)
    pinned_both = pins[0] is not None and pins[1] is not None
    max_terms = int(min(MAX_TERMS, max(0, (n + 1) // 3 if pinned_both else (n - 1) // 3)))
    modes = _rest_modes(rest, pins)
    width = max_terms + max(sum(m) for m in modes)  # a zero-slope condition gives back a term
    coef = np.zeros((2 + width, d))
    for k in (0, 1):
        if pins[k] is not None:
            coef[k] = pins[k]
    chosen, at_rest = [0] * d, [(False, False)] * d
    rss_out, df_out = [0.0] * d, [0] * d
    if n:
        b = _basis(t, t0, span, width)
        rhs = u - b[:, :2] @ coef[:2]
        cands = _candidates(b, rhs, [k for k in (0, 1) if pins[k] is None], coef[:2], pins, modes, max_terms)
        rss_all = [c[5].tolist() for c in cands]  # Python floats: cheaper to compare than numpy scalars
        for j in range(d):
            per = [(n * r[j] / (n - c[6]) ** 2, c[1], c[2][:, j], c[3], c[4], r[j], c[6])
                   for c, r in zip(cands, rss_all, strict=True)]
            known = None if noise is None else (float(noise[0][j]), noise[1])
            best = _choose(per, n, known) if per else None
            if best is None:  # fewer points than free ends: the minimum-norm exact fit
                ends = [k for k in (0, 1) if pins[k] is None]
                best = (0.0, ends, np.linalg.lstsq(b[:, ends], rhs[:, j], rcond=None)[0], (0, 0), 0, 0.0, 0)
            coef[best[1], j] = best[2]
            chosen[j] = sum(1 for c in best[1] if c >= 2)
            at_rest[j] = tuple(bool(m) for m in best[3])
            rss_out[j], df_out[j] = best[5], best[6]
    elif pins[0] is None or pins[1] is None:
        value = pins[0] if pins[0] is not None else pins[1]
        coef[0] = coef[1] = 0.0 if value is None else value

    def curve(tt):
        return _basis(np.atleast_1d(tt), t0, span, width) @ coef

    curve.terms = chosen  # bubble terms chosen per coordinate
    curve.rest = at_rest  # (start, end) held at zero slope, per coordinate
    curve.rss, curve.df, curve.n = rss_out, df_out, n
    return curve


def _candidates(b, rhs, ends, hats, pins, modes, max_terms):
    """Least-squares fits of all coordinates at once for every end condition and number of
    bubble terms: (None, cols, solution (len(cols), d), mode, terms, rss (d,), df)."""
    out = []
    for mode in modes:
        nested = _nested_candidates(b, rhs, ends, pins, mode, max_terms + sum(mode))
        out += nested if nested is not None else _general_candidates(b, rhs, ends, hats, pins, mode, max_terms)
    return out


RANK_TOL = 1e-10  # |R_kk| below this times the largest: the nested design is treated as singular


def _nested_candidates(b, rhs, ends, pins, mode, n_terms):
    """_candidates of one end condition from one QR: None where it does not apply.

    The columns of terms = 0, 1, .. are nested (the ends, then bubbles 0 .. terms - 1), so
    the R of the widest design with y appended gives every prefix: its solution from the
    leading block of R and Q^T y, its RSS from the components of Q^T y it leaves out.
    A rest end's value is eliminated by its zero-slope condition (_rest_map), which keeps
    the columns nested; two conditions (both free ends at rest) and a singular design are
    left to _general_candidates.
    """
    n, d = rhs.shape
    m, off = _rest_map(ends, pins, mode, n_terms, d)
    if m is None:
        return None
    lead = m.shape[1] - n_terms  # columns before the bubbles: the ends not eliminated
    k_max = min(m.shape[1], n - 1)  # a candidate keeps at least one degree of freedom
    if lead > k_max:
        return []
    full = b[:, ends + list(range(2, 2 + n_terms))]
    x, y = (full[:, :k_max], rhs) if not any(mode) else (full @ m[:, :k_max], rhs - full @ off)
    # R of [x y]: R[:k, :k] is the R of the first k columns and R[:k, y] = Q^T y, so the squares
    # in y's columns of R summed from row k down are the RSS of the fit by the first k columns
    r = np.linalg.qr(np.hstack([x, y]), mode="r")
    diag = np.abs(r.diagonal()[:k_max])
    if k_max and diag.min() <= RANK_TOL * diag.max():
        return None
    rss = np.cumsum(r[::-1, k_max:] ** 2, axis=0)[::-1]
    # the solution by the first k columns is R[:k, :k]^-1 (Q^T y)[:k], and R[:k, :k]^-1 is the
    # leading block of R^-1 (upper triangular): a running sum of its columns times Q^T y's rows
    qty = r[:k_max, k_max:]
    r_inv = np.linalg.inv(r[:k_max, :k_max]) if k_max else np.zeros((0, 0))
    z = np.cumsum(r_inv[:, :, None] * qty[None], axis=1).transpose(1, 0, 2)  # z[k - 1]: k columns
    sols = z if not any(mode) else np.einsum("ij,kjd->kid", m[:, :k_max], z) + off
    out = []
    for terms in range(k_max - lead + 1):
        k, cols = lead + terms, ends + list(range(2, 2 + terms))
        sol = sols[k - 1, : len(cols)] if k else off[: len(cols)]
        out.append((None, cols, sol, mode, terms, rss[k], k))
    return out


def _rest_map(ends, pins, mode, n_terms, d):
    """(m, off): the coefficients over ``ends`` + bubbles 0 .. n_terms - 1 as m z + off, z the
    unknowns left by the zero-slope condition of ``mode``; (None, None) for two conditions.

    An end at rest takes its value from the other end and the bubbles (end: b = a + sum_j c_j,
    start: a = b + sum_j (-1)^j c_j, _end_rows); a pinned other end gives the offset.
    """
    width = len(ends) + n_terms
    if sum(mode) > 1:
        return None, None
    if not any(mode):
        return np.eye(width), np.zeros((width, d))
    held = mode.index(1)
    other = 1 - held
    keep = [e for e in ends if e != held] + list(range(2, 2 + n_terms))  # z, by coefficient index
    rows = ends + list(range(2, 2 + n_terms))
    m = np.zeros((width, len(keep)))
    off = np.zeros((width, d))
    for i, c in enumerate(rows):
        if c != held:
            m[i, keep.index(c)] = 1.0
            continue
        if pins[other] is None:
            m[i, keep.index(other)] = 1.0
        else:
            off[i] = pins[other]
        m[i, len(keep) - n_terms :] = 1.0 if held == 1 else (-1.0) ** np.arange(n_terms)
    return m, off


def _general_candidates(b, rhs, ends, hats, pins, mode, max_terms):
    """_candidates of one end condition, one least-squares solve per number of terms."""
    n = len(b)
    out = []
    for terms in range(max_terms + sum(mode) + 1):
        cols = ends + list(range(2, 2 + terms))
        if not any(mode):
            if len(cols) >= n:
                break
            sol = np.linalg.lstsq(b[:, cols], rhs, rcond=None)[0] if cols else np.zeros((0, rhs.shape[1]))
            df = len(cols)
        else:
            sol, df = _constrained_solve(b, rhs, cols, terms, mode, hats, pins)
            if sol is None:
                continue
            if df >= n:
                break
        fit = b[:, cols] @ sol if cols else 0.0
        out.append((None, cols, sol, mode, terms, np.sum((rhs - fit) ** 2, axis=0), df))
    return out


def pooled_noise(curves):
    """(variance (d,), degrees of freedom) of the residuals of several fit_pinned curves pooled:
    the observation noise per coordinate as all of a demonstration's segments show it."""
    rss = np.sum([c.rss for c in curves], axis=0)
    dof = np.sum([[c.n - df for df in c.df] for c in curves], axis=0)
    if np.any(dof <= 0):
        return None
    return rss / dof, int(dof.min())


REST_ALPHA = 0.05  # without a noise estimate: a free end is held at rest unless rejected at this level
REST_ALPHA_KNOWN = 0.01  # with one (the demonstration's pooled noise): see _choose_known


def _choose(cands, n, known=None):
    """The model for one coordinate among (gcv, cols, sol, mode, terms, rss, df) candidates.

    Without rest candidates: the least GCV. With them, rest is the prior (a demonstration
    starts and ends still) and the free-slope fit by GCV is the alternative: the rest
    condition is tested (F-test of the zero-slope constraint against the free fit with the same
    terms, at REST_ALPHA) with as many bubble terms as the free fit or one more (the constraint
    may cost one term for the same shape: an ease-out is a cubic where a free fit may take a
    quadratic; more would let the curve hook flat in the last frame, cheaply, and bias a
    moving end); the rest model kept is the least GCV among those the test does not reject.
    ``known`` = (variance, degrees of freedom) of the noise: _choose_known instead.
    """
    if known is not None and known[0] > 0:
        return _choose_known(cands, *known, n)
    free = [c for c in cands if not any(c[3])]
    best_free = min(free, key=lambda c: c[0]) if free else None
    held = [c for c in cands if any(c[3])]
    if not held or best_free is None or not best_free[1]:
        return best_free if best_free is not None or not held else min(held, key=lambda c: c[0])
    j_free = best_free[4]
    by_terms = {(c[4], c[3]): c for c in cands}
    passed = []
    for r in held:
        f = by_terms.get((r[4], (0, 0)))
        if r[4] not in (j_free, j_free + 1) or f is None:
            continue
        q, resid_df = f[6] - r[6], n - f[6]
        if resid_df <= 0 or q <= 0 or f[5] <= 0:
            continue
        if ((r[5] - f[5]) / q) / (f[5] / resid_df) <= _f_quantile(q, resid_df, REST_ALPHA):
            passed.append(r)
    return min(passed, key=lambda c: c[0]) if passed else best_free


def _choose_known(cands, var, dof, n):
    """The candidate of least small-sample-corrected Akaike criterion with the noise variance
    known (RSS / var + 2 df + 2 df (df + 1) / (n - df - 1), the corrected form of Mallows'
    C_p), each end held at rest credited the REST_ALPHA_KNOWN quantile of chi^2(1) less 2.

    Against the free fit with the same terms that credit is the test _choose makes (at a
    stricter level: the rest prior is firm at a demonstration's ends); unlike the nested
    test it also weighs rest fits with fewer terms, or one more (with its condition it has
    the same degrees of freedom). The correction matters on the 10-14-frame segments that
    end mid-edge: plain C_p let 4 terms follow the noise there and levered the end point
    (model-only proxy, 200 seeds: ladder 3 -> 1 ends over 1 mm off, corner-pivot 2 -> 1).
    """
    credit = _f_quantile(1, dof, REST_ALPHA_KNOWN) - 2.0

    def aicc(c):
        df = c[6]
        if df and n - df - 1 <= 0:
            return math.inf
        return c[5] / var + 2.0 * df + (2.0 * df * (df + 1) / (n - df - 1) if df else 0.0)

    free = [c for c in cands if not any(c[3])]
    j_free = min(free, key=aicc)[4] if free else None
    kept = [c for c in cands if not any(c[3]) or j_free is None or c[4] <= j_free + 1]
    return min(kept, key=lambda c: aicc(c) - credit * sum(1 for m in c[3] if m))


def _f_quantile(q, nu, alpha):
    """Upper alpha quantile of F(q, nu) for q = 1 (squared t, Cornish-Fisher) or q = 2 (exact)."""
    if q >= 2:
        return nu / 2.0 * (alpha ** (-2.0 / nu) - 1.0)
    z = {0.01: 2.5758293, 0.05: 1.9599640}.get(alpha)  # two-sided normal quantile
    if z is None:
        raise ValueError("REST_ALPHA must be 0.01 or 0.05")
    t = (z + (z**3 + z) / (4 * nu) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * nu**2)
         + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * nu**3))
    return t * t


def _rest_modes(rest, pins):
    """Candidate end conditions (start, end), each 0 (free slope) or 1 (zero slope); only
    free ends may be held at rest."""
    rules = tuple(rest) if isinstance(rest, (tuple, list)) else (rest, rest)
    options = []
    for rule, pin in zip(rules, pins, strict=True):
        if rule is False or rule is None or pin is not None:
            options.append((0,))
        elif rule is True:
            options.append((1,))
        elif rule == "auto":
            options.append((0, 1))
        else:
            raise ValueError(f"rest must be 'auto', True or False, not {rule!r}")
    return [(s, e) for s in options[0] for e in options[1]]


def _end_rows(mode, terms):
    """Rows over [a, b, c_0 .. c_{terms-1}] of the zero-slope conditions of ``mode``.

    The curve's slope in s at s = 1 is b - a - sum_j c_j P_j(1) = b - a - sum_j c_j, and at
    s = 0 it is b - a + sum_j c_j P_j(-1) = b - a + sum_j (-1)^j c_j.
    """
    rows = []
    for k, on in enumerate(mode):
        if on:
            g = np.zeros(2 + terms)
            g[0], g[1] = -1.0, 1.0
            g[2:] = -1.0 if k == 1 else (-1.0) ** np.arange(terms)
            rows.append(g)
    return np.array(rows).reshape(len(rows), 2 + terms)


def _constrained_solve(b, y, cols, terms, mode, hats, pins):
    """Least squares for the coefficients ``cols`` of y (K, d) ~ b[:, cols] under the
    zero-slope conditions of ``mode`` (_end_rows); returns (solution (len(cols), d), degrees of
    freedom), or (None, 0) when infeasible. Pinned end values move to the right-hand side;
    the constrained solution is a particular one plus the constraints' null space, fitted
    to the residual.
    """
    g = _end_rows(mode, terms)
    h = -sum(np.outer(g[:, e], hats[e]) for e in (0, 1) if pins[e] is not None) * np.ones((len(g), y.shape[1]))
    if not cols:
        return (np.zeros((0, y.shape[1])), 0) if np.allclose(h, 0.0, atol=1e-12) else (None, 0)
    return _equality_lstsq(b[:, cols], y, g[:, cols], h)


def _equality_lstsq(a, y, c, h):
    """x minimising |a x - y| subject to c x = h (y, h may have several columns); returns
    (x, degrees of freedom left) or (None, 0) when the constraints cannot hold. A particular
    solution plus the constraints' null space, fitted to the residual."""
    _, sv, vt = np.linalg.svd(c)
    rank = int(np.sum(sv > 1e-10 * max(1.0, sv.max(initial=0.0))))
    x0 = np.linalg.lstsq(c, h, rcond=None)[0]
    atol = 1e-9 * max(1.0, float(np.abs(h).max(initial=0.0)))
    if not np.all(np.abs(c @ x0 - h) <= atol + 1e-5 * np.abs(h)):  # np.allclose's test, less overhead
        return None, 0
    null = vt[rank:].T
    df = a.shape[1] - rank
    if df == 0:
        return x0, 0
    z = np.linalg.lstsq(a @ null, y - a @ x0, rcond=None)[0]
    return x0 + null @ z, df


def _basis(tt, t0, span, terms):
    """(M, 2 + terms): the two end-point hats, then the bubbles s (1 - s) P_j(2 s - 1)."""
    s = np.minimum(np.maximum((np.asarray(tt, dtype=float) - t0) / span, 0.0), 1.0)
    out = np.empty((2 + terms, len(s)))  # filled by rows, returned transposed
    np.subtract(1.0, s, out=out[0])
    out[1] = s
    if terms:
        # Bonnet's recurrence, in legvander's order of operations (same values, less overhead)
        x, bubble = 2 * s - 1, s * (1 - s)
        prev, cur = 1.0, x  # P_0, P_1
        out[2] = bubble
        for j in range(1, terms):
            np.multiply(bubble, cur, out=out[2 + j])
            prev, cur = cur, (cur * x * (2 * j + 1) - prev * j) / (j + 1)
    return out.T


def fit_chain(pieces, fixed=None, rest=None):
    """End points of consecutive curves fitted jointly: each piece ends where the next starts.

    ``pieces`` is a list of (t (K,), u (K, d), t0, t1, terms (d,)): a piece's observations, its
    time span and the bubble terms per coordinate (as fit_pinned's GCV chose them for it alone).
    The curves are those of fit_pinned, piece k running from end point k to end point k + 1;
    all of them are fitted in one least-squares problem per coordinate, so an end point shared
    by a short and a long piece is placed by the data of both (weighted by how many frames each
    has) rather than by either piece's extrapolation. ``fixed`` maps end point indices to known
    values (d,). ``rest`` = (start (d,), end (d,)) flags: coordinates in which the chain's
    first piece starts, and its last piece ends, at rest (zero slope, as fit_pinned holds a
    demonstration's free ends). Returns the end points (len(pieces) + 1, d).
    """
    fixed = fixed or {}
    d = next(np.shape(u)[1] for _, u, *_ in pieces)
    m = len(pieces) + 1
    out = np.zeros((m, d))
    for k, v in fixed.items():
        out[k] = np.asarray(v, dtype=float).reshape(d)
    free = [k for k in range(m) if k not in fixed]
    col = {k: c for c, k in enumerate(free)}
    # each piece's basis once, for its most terms: fewer terms are its leading columns
    bases = [_basis(np.asarray(t, dtype=float), t0, max(t1 - t0, 1e-12), max(int(n) for n in terms))
             for t, _, t0, t1, terms in pieces]
    for j in range(d):
        n_cols = len(free) + sum(int(p[4][j]) for p in pieces)
        rows, rhs = [], []
        start = len(free)
        for k, (t, u, _, _, terms) in enumerate(pieces):
            if not len(t):
                start += int(terms[j])
                continue
            b = bases[k][:, : 2 + int(terms[j])]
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
            a, y = np.concatenate(rows), np.concatenate(rhs)
            cons = _chain_rest_rows(pieces, j, rest, col, out, n_cols)
            sol = None
            if cons is not None:
                sol = _equality_lstsq(a, y, *cons)[0]
            if sol is None:
                sol = np.linalg.lstsq(a, y, rcond=None)[0]
            for k in free:
                out[k, j] = sol[col[k]]
    return out


def _chain_rest_rows(pieces, j, rest, col, out, n_cols):
    """(c, h) of the zero-slope conditions of fit_chain's first and last pieces in coordinate
    j, over its unknowns (free end points, then each piece's bubble terms); None if none."""
    if rest is None:
        return None
    rows, h = [], []
    starts = np.cumsum([len(col)] + [int(p[4][j]) for p in pieces])
    for k, end in ((0, 0), (len(pieces) - 1, 1)):
        if not rest[end][j] or not len(pieces[k][0]):
            continue
        terms = int(pieces[k][4][j])
        local = _end_rows((end == 0, end == 1), terms)[0]  # over this piece's [a, b, c_0 ..]
        g = np.zeros(n_cols)
        known = 0.0
        for e, w in ((k, local[0]), (k + 1, local[1])):
            if e in col:
                g[col[e]] += w
            else:
                known += w * out[e, j]
        g[starts[k] : starts[k] + terms] = local[2:]
        rows.append(g)
        h.append(-known)
    return (np.array(rows), np.array(h)) if rows else None


def fit_on_feature(feature, t, q, t0, t1, start=None, end=None, rest="auto", noise=None):
    """A smooth path on ``feature`` through observations q (K, 3) at t, pinned at start/end configs.

    The smooth curve is fitted in configuration space (where a demonstrated motion is
    smooth whatever the feature's parametrisation: near the class-3 pole theta(t) is
    not) and each of its points is then mapped to the feature by the metric-nearest
    point, so the result lies on the feature exactly and its parameters u(t) are smooth.
    Returns curve(times) -> (configs (M, 3), params (M, d)); ``curve.terms`` are the bubble
    terms chosen per configuration coordinate, ``curve.rest`` the free ends held at rest
    (``rest`` and ``noise`` as in fit_pinned); ``curve.space`` is the configuration-space fit.
    """
    space = fit_pinned(t, q, t0, t1, start, end, rest, noise)
    curve = _on_feature(feature, space, q, start, end)
    curve.terms = space.terms
    curve.rest = space.rest
    curve.space = space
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
