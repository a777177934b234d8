"""feature_for: the c-space feature of a reduced contact set, by the rank of its constraints.

Every contact contributes rows linear in T at fixed theta (geometry.py). With an ee contact
theta is fixed and the rows are a plain linear system; otherwise two independent rows give a
theta-edge, parallel rows fix theta* by their consistency, and a third row is solved along
a pair's edge by bracketed root finding in theta (numeric projection as the fallback).
"""

import math
from itertools import combinations

import numpy as np

from apo_cspace.features.base import InfeasibleContactSet, dot_rows, trig, trig_rows, wrap
from apo_cspace.features.edges import FixedThetaLine, ThetaEdge, cramer, eval_rows, solve_pair
from apo_cspace.features.facets import Facet
from apo_cspace.features.free import FreeSpace
from apo_cspace.features.geometry import contact_geometry
from apo_cspace.features.roots import bracketed_roots, tangent_roots
from apo_cspace.features.vertex import Vertex
from apo_cspace.numeric import project_numeric

PARALLEL_EPS = 1e-9  # |n1 x n2| below this at every theta: the two rows are parallel
RANK_EPS = 1e-9  # smallest singular value of a fixed-theta row matrix counted as independent
CONSISTENT_TOL = 1e-9  # m: a row residual below this is satisfied
VALID_SLACK = 1e-9  # m: a solution this far outside its validity range still counts
ANGLE_TOL = 1e-9  # rad: two ee contacts agree on theta
GRID = 721  # theta samples on [-pi, pi] for bracketing roots (0.5 degree)
APPLY_PAD = 2  # grid steps kept around the contacts' common applicability range
ARC_SLACK = 1e-9  # rad: rounding allowance on the applicability intervals when ruling vertices out
NARROW = 1e-6  # rad: common applicability intervals up to this wide are checked by one bound
NUMERIC_TOL = 1e-9  # m: the residual below which project_numeric counts a pose as converged
# Row normals and offsets are trig polynomials of degree <= 2 in theta, so "zero at every
# theta" is decided exactly on a few distinct samples.
PROBE = np.linspace(-np.pi, np.pi, 10)[:-1] + 0.1234
_THETA_GRID = np.linspace(-np.pi, np.pi, GRID)
_THETA_GRID.flags.writeable = False
_EDGE_KINDS = {("ve", "ve"): "edge-class1", ("ev", "ev"): "edge-class2", ("ev", "ve"): "edge-class3"}


def feature_for(table, contacts, geometry=None):
    """The Feature of a contact set (iterable of Contact); InfeasibleContactSet if there is none.

    ``geometry`` (optional) is a callable Contact -> ContactGeometry, e.g. a memoised
    contact_geometry shared by the features of one scene.
    """
    contacts = frozenset(contacts)
    if not contacts:
        return FreeSpace(table)
    geometry = geometry or (lambda c: contact_geometry(table, c))
    geoms = [geometry(c) for c in sorted(contacts)]
    rows_n = np.concatenate([g.rows_n for g in geoms])
    rows_k = np.concatenate([g.rows_k for g in geoms])
    owner = [k for k, g in enumerate(geoms) for _ in range(len(g.rows_k))]
    fixed = [g for g in geoms if g.theta_fixed is not None]
    if fixed:
        theta = fixed[0].theta_fixed
        for g in fixed[1:]:
            if abs(wrap(g.theta_fixed - theta)) > ANGLE_TOL:
                raise InfeasibleContactSet(
                    f"{_name(contacts)}: {fixed[0].contact} needs theta = {theta:.6f} but {g.contact} needs {g.theta_fixed:.6f}"
                )
        return _best(contacts, [_at_fixed_theta(table, contacts, geoms, rows_n, rows_k, theta, "edge-class0")])
    rows_n, rows_k, owner, dets = _drop_duplicate_rows(rows_n, rows_k, owner, PROBE)
    if len(rows_k) == 1:
        return Facet(table, contacts, geoms[owner[0]], geoms)
    pairs = list(combinations(range(len(rows_k)), 2))
    det_max, det_min = dets.max(axis=0), dets.min(axis=0)
    parallel = [pr for pr in pairs if det_max[pr] < PARALLEL_EPS]
    if parallel:
        i, j = parallel[0]
        found = []
        for theta in _parallel_thetas(rows_n, rows_k, i, j, contacts):
            try:
                found.append(_at_fixed_theta(table, contacts, geoms, rows_n, rows_k, theta, "edge-parallel"))
            except InfeasibleContactSet as e:
                last = e
        if not found:
            raise last
        return _best(contacts, found)
    base = max(pairs, key=lambda pr: det_min[pr])
    if len(rows_k) == 2:
        return ThetaEdge(table, contacts, geoms, rows_n, rows_k, _edge_kind(geoms, owner, base))
    return _along_edge(table, contacts, geoms, rows_n, rows_k, owner, base, _THETA_GRID)


def _pair_dets(n):
    """|n_i x n_j| (N, R, R) for every pair of row normals n (N, R, 2)."""
    return np.abs(n[:, :, None, 0] * n[:, None, :, 1] - n[:, :, None, 1] * n[:, None, :, 0])


def _drop_duplicate_rows(rows_n, rows_k, owner, grid):
    """Remove rows that repeat another row's constraint at every theta (an implied contact).

    Returns the kept rows_n, rows_k, owner and |n_i x n_j| of the kept rows on the grid (N, R, R).
    """
    n_grid, d_grid = eval_rows(rows_n, rows_k, grid)
    dets = _pair_dets(n_grid)
    parallel = dets.max(axis=0) < PARALLEL_EPS
    keep = []
    for r in range(len(rows_k)):
        dup = False
        for k in keep:
            if parallel[k, r]:
                sign = np.sign(np.sum(n_grid[:, k] * n_grid[:, r], axis=1))
                dup = np.max(np.abs(d_grid[:, r] - sign * d_grid[:, k])) < CONSISTENT_TOL
            if dup:
                break
        if not dup:
            keep.append(r)
    return rows_n[keep], rows_k[keep], [owner[r] for r in keep], dets[:, keep][:, :, keep]


def _name(contacts):
    return "{" + ", ".join(str(c) for c in sorted(contacts)) + "}"


def _edge_kind(geoms, owner, pair):
    a, b = owner[pair[0]], owner[pair[1]]
    if a == b:
        return "edge-vv"
    kinds = tuple(sorted((geoms[a].contact.kind, geoms[b].contact.kind)))
    return _EDGE_KINDS.get(kinds, "edge-vv")


def _best(contacts, found):
    """The applicable candidate: the feature with the largest validity margin; raise if none.

    Vertices found on several branches (one per theta*) merge into one Vertex whose
    candidates are the applicable solutions, best first; other applicable lines become the
    chosen line's ``alternatives``.
    """
    found = sorted(found, key=lambda fm: -fm[1])
    feat, margin = found[0]
    if margin < -VALID_SLACK:
        raise InfeasibleContactSet(f"{_name(contacts)}: outside the validity range (margin {margin:.3g} m)")
    good = [f for f, m in found if m >= -VALID_SLACK]
    if len(good) > 1 and all(isinstance(f, Vertex) for f in good):
        return Vertex(feat.table, contacts, feat.geoms, np.concatenate([f.candidates for f in good]))
    if len(good) > 1 and all(isinstance(f, FixedThetaLine) for f in good):
        feat.alternatives = tuple(good[1:])
    return feat


def _at_fixed_theta(table, contacts, geoms, rows_n, rows_k, theta, line_kind):
    """(feature, margin) when theta is known: a linear system in T of rank 2 (vertex) or 1 (line)."""
    t, res, rank = _solve_rows_at(rows_n.tolist(), rows_k.tolist(), float(theta))
    if res > CONSISTENT_TOL:
        raise InfeasibleContactSet(f"{_name(contacts)}: contradictory at theta = {theta:.6f} (residual {res:.3g} m)")
    if rank == 2:
        q = np.array([t[0], t[1], theta])
        feat = Vertex(table, contacts, geoms, q[None, :])
        return feat, feat.margin_at(q)
    anchor = next(g for g in geoms if g.p_e is not None)
    feat = FixedThetaLine(table, contacts, geoms, theta, anchor, line_kind)
    return feat, feat.angle_margin_at(theta)


def _solve_rows_at(rows_n, rows_k, theta):
    """The rows n_i(theta) . T = d_i(theta) at one theta, on Python floats (a few rows: numpy's
    per-call cost was most of the solve) -> (T (2,), largest row residual, rank).

    Rank 2 when the smallest singular value of the (R, 2) normal matrix exceeds RANK_EPS (its
    square is det(N^T N) / s_0^2, and det(N^T N) the sum of the squared cross products of
    the rows, which stays exact where rows are parallel); T is then solved from the pair of
    rows with the largest cross product (any independent pair gives the solution of a
    consistent system). Rank 1: the least-norm solution along the rows' common normal.
    """
    c, s = math.cos(theta), math.sin(theta)
    n = [(a[0][0] + c * a[1][0] + s * a[2][0], a[0][1] + c * a[1][1] + s * a[2][1]) for a in rows_n]
    d = [k[0] + c * k[1] + s * k[2] for k in rows_k]
    best, pair, gram = 0.0, None, 0.0
    for i in range(len(n)):
        for j in range(i + 1, len(n)):
            cross = n[i][0] * n[j][1] - n[i][1] * n[j][0]
            gram += cross * cross
            if abs(cross) > best:
                best, pair = abs(cross), (i, j)
    total = sum(x * x + y * y for x, y in n)  # s_0^2 + s_1^2
    s0_sq = 0.5 * (total + math.sqrt(max(total * total - 4.0 * gram, 0.0)))
    if pair is not None and gram > (RANK_EPS * RANK_EPS) * s0_sq:
        i, j = pair
        det = n[i][0] * n[j][1] - n[i][1] * n[j][0]
        t = ((d[i] * n[j][1] - d[j] * n[i][1]) / det, (n[i][0] * d[j] - n[j][0] * d[i]) / det)
        rank = 2
    else:
        big = max(range(len(n)), key=lambda r: n[r][0] ** 2 + n[r][1] ** 2)
        norm = math.hypot(*n[big])
        if norm == 0.0:
            return (0.0, 0.0), max(abs(v) for v in d), 0
        u = (n[big][0] / norm, n[big][1] / norm)  # the common normal
        along = sum((x * u[0] + y * u[1]) * v for (x, y), v in zip(n, d, strict=True)) / total
        t, rank = (along * u[0], along * u[1]), 1
    res = max(abs(x * t[0] + y * t[1] - v) for (x, y), v in zip(n, d, strict=True))
    return t, res, rank


def _parallel_thetas(rows_n, rows_k, i, j, contacts):
    """theta* where two rows with parallel normals (n_j = sign n_i) are consistent: A + B cos + C sin = 0."""
    n0, _ = eval_rows(rows_n, rows_k, np.array([0.0]))
    sign = 1.0 if n0[0, i] @ n0[0, j] > 0 else -1.0
    a, b, c = rows_k[j] - sign * rows_k[i]
    r = np.hypot(b, c)
    if r < CONSISTENT_TOL:
        what = "dependent (the same constraint twice)" if abs(a) < CONSISTENT_TOL else "parallel and never consistent"
        raise InfeasibleContactSet(f"{_name(contacts)}: contacts are {what}")
    ratio = -a / r
    if abs(ratio) > 1 + 1e-12:
        raise InfeasibleContactSet(f"{_name(contacts)}: parallel contacts never hold together")
    phi = np.arctan2(c, b)
    delta = float(np.arccos(np.clip(ratio, -1.0, 1.0)))
    roots = [float(wrap(phi + delta))]
    if delta > 1e-12:
        roots.append(float(wrap(phi - delta)))
    return roots


def _along_edge(table, contacts, geoms, rows_n, rows_k, owner, base, grid):
    """Three or more rows without parallel pairs: solve the others along the base pair's edge."""
    bn, bk = rows_n[list(base)], rows_k[list(base)]
    others = [r for r in range(len(rows_k)) if r not in base]
    ok = rows_k[others]
    all_n = rows_n[list(base) + others]  # the pair's normals first

    def h(theta):
        tr = trig(theta)
        n = trig_rows(tr, all_n)  # one pass for every row's normal; the offsets stay two products
        t, _ = cramer(n, tr @ bk.T)  # (the rounding of a product's column depends on its width)
        return dot_rows(n[:, 2:], t) - tr @ ok.T, t

    # A vertex must lie where every contact applies (_best rejects the others), so roots are
    # only searched there: fewer brackets, and no double-root search far from any solution.
    applies = np.flatnonzero(_applicable(geoms, grid, APPLY_PAD * (grid[1] - grid[0])))
    live = None
    if len(applies) >= 2:  # (a single theta would take another matmul path: other rounding)
        hg, tg = h(grid[applies])  # the values h(grid) has there, bit for bit
        live = np.max(np.abs(hg), axis=0) > CONSISTENT_TOL
    if live is None or not live[0]:  # is every extra row implied? Only the whole grid tells
        hg, tg = h(grid)
        live = np.max(np.abs(hg), axis=0) > CONSISTENT_TOL
        if not np.any(live):  # every extra row is implied by the pair: still an edge
            return ThetaEdge(table, contacts, geoms, bn, bk, _edge_kind(geoms, owner, base))
        if not len(applies):
            raise InfeasibleContactSet(f"{_name(contacts)}: overdetermined or outside the validity range "
                                       "(the contacts never apply at one theta)")
        hg, tg = hg[applies], tg[applies]
    grid = grid[applies]
    r = int(np.flatnonzero(live)[0])

    def f(th):
        return h(th)[0][:, r]

    roots = np.r_[bracketed_roots(f, grid, hg[:, r]), tangent_roots(f, grid, hg[:, r])]
    cand = []
    if len(roots):
        res, t = h(roots)
        ok = np.max(np.abs(res), axis=1) < CONSISTENT_TOL
        cand = [np.array([t[k, 0], t[k, 1], roots[k]]) for k in np.flatnonzero(ok)]
    if not cand and not _rules_out_vertices(geoms, table.m_radius, bn, bk, rows_n[others[r]], rows_k[others[r]]):
        cand = _numeric_candidates(table, contacts, grid, hg, tg)
    if not cand:
        raise InfeasibleContactSet(f"{_name(contacts)}: overdetermined or outside the validity range, no "
                                   "configuration satisfies every contact where they all apply")
    cand = _dedupe(np.array(cand))
    margin = Vertex(table, contacts, geoms, cand).margin_on(cand)
    return _best(contacts, [(Vertex(table, contacts, geoms, q[None, :]), float(m)) for q, m in zip(cand, margin, strict=True)])


def _applicable(geoms, theta, pad):
    """(N,) bool: theta within pad (rad) of every contact's applicability interval."""
    ok = np.ones(len(theta), dtype=bool)
    for g in geoms:
        if g.centre is not None:
            ok &= np.abs(wrap(theta - g.centre)) <= g.half + pad
    return ok


def _common_arcs(geoms, slack):
    """The intersection of the contacts' applicability intervals, each widened by slack (rad).

    Returns its pieces [(lo, hi), ...] (hi - lo < 2 pi, an empty list when the intervals never
    meet), or None when it is the whole circle. Each piece starts where one interval does.
    """
    arcs = [(g.centre - g.half - slack, 2 * (g.half + slack)) for g in geoms
            if g.centre is not None and g.half + slack < np.pi]  # fmt: skip
    if not arcs:
        return None
    pieces = []
    for start, _ in arcs:
        left = []  # how far each interval reaches beyond start, if it holds start
        for lo, length in arcs:
            offset = (start - lo) % (2 * np.pi)
            if offset > length:
                break
            left.append(length - offset)
        else:
            pieces.append((start, start + min(left)))
    return pieces


def _rules_out_vertices(geoms, rho, bn, bk, nr, kr):
    """True when no pose satisfying every row to NUMERIC_TOL lies where every contact applies.

    Then the numeric fallback could only find vertices that _best rejects. Decided where the
    contacts' common applicability interval is empty or narrow (a touching pair of intervals,
    e.g. two contacts that hold on opposite sides of one ee configuration): the extra row
    (nr, kr) along the base pair's edge (bn, bk) is bounded away from zero there by its value
    at the piece's middle and a Lipschitz bound from the coefficients (cspace-math.md 1.4:
    every normal and offset is a + b cos + c sin). Wider intervals are left to the fallback.
    """
    pieces = _common_arcs(geoms, VALID_SLACK / rho + ARC_SLACK)
    if pieces is None or any(hi - lo > NARROW for lo, hi in pieces):
        return False
    n_coef = np.concatenate([bn, nr[None]]).transpose(0, 2, 1).reshape(-1, 3)  # (a, b, c) per component
    k_coef = np.concatenate([bk, kr[None]])
    m_n, d_n = _trig_bounds(n_coef)
    m_d, d_d = _trig_bounds(k_coef)
    for lo, hi in pieces:
        mid, w = np.array([0.5 * (lo + hi)]), 0.5 * (hi - lo)
        t, det = solve_pair(bn, bk, mid)
        det_min = abs(det[0]) - 4 * m_n * d_n * w  # |(n00 n11 - n01 n10)'| <= 4 m_n d_n
        if det_min <= 0:
            return False
        t_max = 2 * np.sqrt(2) * m_n * m_d / det_min  # |adj(N) d| / |det|
        inv = 2 * m_n / det_min  # |N^-1|
        # |h'| with h = n_r . T - d_r and T' = N^-1 (d' - N' T)
        lip = np.sqrt(2) * d_n * t_max + np.sqrt(2) * m_n * inv * (np.sqrt(2) * d_d + 2 * d_n * t_max) + d_d
        tol = NUMERIC_TOL * (1 + 2 * m_n * inv)  # |h| at a pose whose rows are all within NUMERIC_TOL
        tr = trig(mid)
        h_mid = abs(float((tr @ nr)[0] @ t[0] - (tr @ kr)[0]))
        if h_mid - lip * w <= 2 * tol:
            return False
    return True


def _trig_bounds(coef):
    """Bounds on |f| and |f'| over theta for the rows f = a + b cos + c sin of coef (R, 3)."""
    amp = np.hypot(coef[:, 1], coef[:, 2])
    return float(np.max(np.abs(coef[:, 0]) + amp)), float(np.max(amp))


def _numeric_candidates(table, contacts, grid, hg, tg):
    """Last resort: Gauss-Newton (numeric projection) from local minima of the residual along the edge."""
    size = np.sum(hg**2, axis=1)
    k = np.flatnonzero((size <= np.roll(size, 1)) & (size <= np.roll(size, -1)))
    if not len(k):
        return []
    seeds = np.column_stack([tg[k], grid[k]])
    proj = project_numeric(table, contacts, seeds)
    return [q for q, ok in zip(proj.poses, proj.converged, strict=True) if ok]


def _dedupe(cand):
    keep = []
    for q in cand:
        q = q.copy()
        q[2] = float(wrap(q[2]))
        if all(np.max(np.abs(np.r_[q[:2] - p[:2], wrap(q[2] - p[2])])) > 1e-7 for p in keep):
            keep.append(q)
    return np.array(keep)
