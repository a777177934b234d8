"""1-D c-space edges: theta-parametrised pairs (classes 1-3, vv) and lines at a fixed theta (class 0, parallel)."""

import numpy as np

from apo_cspace.features.base import Feature, as_poses, trig, trig_rows, unwrap_to
from apo_cspace.features.roots import dyadic_bisect

RANGE_GRID = 2881  # theta samples on [-pi, pi] when searching a theta-edge's valid intervals (0.125 deg)
RANGE_STEPS = 32  # bisection steps refining each interval end (grid step / 2^32 ~ 5e-13 rad)

# Cramer's determinant below this is a pole of a class-3 edge (moving edge parallel to the
# fixed edge): the solution runs off to infinity there, clamping keeps it finite and far.
DET_FLOOR = 1e-12


def eval_rows(rows_n, rows_k, theta, tr=None):
    """Row normals (N, R, 2) and offsets (N, R) at theta (N,); ``tr`` = trig(theta) if known."""
    tr = trig(theta) if tr is None else tr
    return trig_rows(tr, rows_n), tr @ rows_k.T


def solve_pair(rows_n, rows_k, theta, tr=None):
    """Translations T (N, 2) solving two rows n_i(theta).T = d_i(theta) by Cramer's rule, and det D (N,)."""
    return cramer(*eval_rows(rows_n, rows_k, theta, tr))


def cramer(n, d):
    """solve_pair on rows already evaluated: normals n (N, 2, 2) (or more rows, the first two
    used) and offsets d (N, 2)."""
    n00, n01, n10, n11 = n[:, 0, 0], n[:, 0, 1], n[:, 1, 0], n[:, 1, 1]
    det = n00 * n11 - n01 * n10
    small = np.abs(det) < DET_FLOOR
    safe = np.where(small, np.where(det < 0, -DET_FLOOR, DET_FLOOR), det) if small.any() else det
    t = np.empty((len(det), 2))
    t[:, 0] = (d[:, 0] * n11 - d[:, 1] * n01) / safe
    t[:, 1] = (n00 * d[:, 1] - n10 * d[:, 0]) / safe
    return t, det


class ThetaEdge(Feature):
    """Two independent constraint rows: the curve theta -> (T(theta), theta), parameter theta.

    kind ``edge-class1`` (ve+ve, eq. 19), ``edge-class2`` (ev+ev, eq. 20), ``edge-class3``
    (ve+ev, eq. 21) or ``edge-vv`` (vertex on vertex, the circle T = b - R(theta) a).
    ``params`` keeps the observed theta (the projection of note 1.4).
    """

    dimension = 1
    param_names = ("theta",)

    def __init__(self, table, contacts, geoms, rows_n, rows_k, kind):
        super().__init__(table, contacts, geoms)
        self.kind = kind
        self._rows_n = np.asarray(rows_n, dtype=float)
        self._rows_k = np.asarray(rows_k, dtype=float)

    def params(self, q):
        return as_poses(q)[:, 2:3].copy()

    def point(self, u):
        theta = np.asarray(u, dtype=float).reshape(-1)
        t, _ = solve_pair(self._rows_n, self._rows_k, theta)
        return np.column_stack([t, theta])

    def point_and_tangent(self, u):
        """Configurations q (N, 3) at parameters u (N, 1) and their derivatives dq/dtheta (N, 3).

        From n(theta) T = d(theta): n T' = d' - n' T, solved with the same 2x2 matrix.
        """
        theta = np.asarray(u, dtype=float).reshape(-1)
        tr = trig(theta)
        dtr = np.stack([np.zeros_like(theta), -tr[:, 2], tr[:, 1]], axis=1)  # d/dtheta [1, cos, sin]
        n = np.einsum("nj,rjk->nrk", tr, self._rows_n)
        d = tr @ self._rows_k.T
        dn = np.einsum("nj,rjk->nrk", dtr, self._rows_n)
        dd = dtr @ self._rows_k.T
        det = n[:, 0, 0] * n[:, 1, 1] - n[:, 0, 1] * n[:, 1, 0]
        det = np.where(np.abs(det) < DET_FLOOR, np.where(det < 0, -DET_FLOOR, DET_FLOOR), det)

        def solve(b):
            return np.stack([(b[:, 0] * n[:, 1, 1] - b[:, 1] * n[:, 0, 1]) / det,
                             (n[:, 0, 0] * b[:, 1] - n[:, 1, 0] * b[:, 0]) / det], axis=1)

        t = solve(d)
        dt = solve(dd - np.einsum("nrk,nk->nr", dn, t))
        return np.column_stack([t, theta]), np.column_stack([dt, np.ones_like(theta)])

    def valid_intervals(self):
        """Theta intervals [(lo, hi), ...] where validity >= 0, ends refined by bisection.

        An interval that wraps through theta = pi is returned once, with hi > pi. Computed
        once per feature.
        """
        br = self._brackets()
        if isinstance(br, list):
            return list(br)
        return self._refined(np.arange(len(br)))

    def valid_intervals_near(self, theta):
        """The valid_intervals() (same values, same order) that may contain theta or hold its nearest end.

        Only those intervals' ends are refined: on a noisy edge with many intervals a
        clamp needs two or three of them. The others provably lie farther away: each end's
        grid bracket bounds the distance to it (circular distance, 1e-9 rad slack).
        """
        br = self._brackets()
        if isinstance(br, list):
            return list(br)
        if not len(br):
            return []
        x = float(theta)
        lo_hull = _arc_distance(x, br[:, 0], br[:, 3])  # the refined interval lies in [lo_out, hi_out]
        up = np.minimum(_arc_distance(x, br[:, 0], br[:, 1]) + (br[:, 1] - br[:, 0]),
                        _arc_distance(x, br[:, 2], br[:, 3]) + (br[:, 3] - br[:, 2]))
        return self._refined(np.flatnonzero(lo_hull <= np.min(up) + 1e-9))

    def _brackets(self):
        """Grid brackets (n, 4) of the intervals' ends: lo_out, lo_in, hi_in, hi_out (scan order,
        thetas past pi unwrapped), or the final list when there are no ends to refine. Cached."""
        if getattr(self, "_bracket_cache", None) is None:
            self._bracket_cache = self._search_brackets()
            self._ends = {}
        return self._bracket_cache

    def _search_brackets(self):
        grid = np.linspace(-np.pi, np.pi, RANGE_GRID)
        ok = self.angle_margin(grid) >= 0  # outside an applicability interval validity is < 0
        ok[ok] = self.validity(grid[ok, None]) >= 0
        if ok.all():
            return [(-np.pi, np.pi)]
        if not ok.any():
            return []
        start = int(np.flatnonzero(~ok)[0])  # roll so that the scan starts and ends outside
        order = np.r_[start : len(grid) - 1, 0 : start + 1]
        th = grid[order]
        th = np.where(np.arange(len(th)) >= len(grid) - 1 - start, th + 2 * np.pi, th)
        inside = ok[order]
        edges = np.flatnonzero(np.diff(inside.astype(int)))
        starts, ends = edges[0::2], edges[1::2]
        n = min(len(starts), len(ends))
        starts, ends = starts[:n], ends[:n]
        return np.column_stack([th[starts], th[starts + 1], th[ends], th[ends + 1]])

    def _refined(self, idx):
        """Refined intervals [(lo, hi), ...] of bracket rows idx (ascending), bisecting only new ones."""
        br, ends = self._bracket_cache, self._ends
        new = [int(i) for i in idx if int(i) not in ends]
        if new:
            b = br[new]
            both = self._refine(np.r_[b[:, 0], b[:, 3]], np.r_[b[:, 1], b[:, 2]])
            for k, i in enumerate(new):
                lo, hi = float(both[k]), float(both[len(new) + k])
                ends[i] = (lo - 2 * np.pi, hi - 2 * np.pi) if lo > np.pi else (lo, hi)
        return [ends[int(i)] for i in idx]

    def _refine(self, outside, inside):
        """Validity boundaries between thetas outside and inside (bisection, all ends at once)."""
        outside, inside = np.array(outside, dtype=float), np.array(inside, dtype=float)
        if not len(inside):
            return inside
        ok_in = np.ones(len(inside), dtype=bool)
        _, inside, _, _ = dyadic_bisect(lambda th: self.validity(th[:, None]) >= 0, outside, inside,
                                        ~ok_in, ok_in, lambda ok, _a, _b: ok, RANGE_STEPS)
        return inside

    def determinant(self, theta):
        """Cramer's determinant D(theta) (N,): zero at a pole."""
        return solve_pair(self._rows_n, self._rows_k, np.asarray(theta, dtype=float).reshape(-1))[1]


def _arc_distance(x, a, b):
    """Circular distance (n,) from angle x to the arcs [a, b] (a <= b < a + 2 pi)."""
    t = np.mod(x - a, 2 * np.pi)
    return np.where(t <= b - a, 0.0, np.minimum(t - (b - a), 2 * np.pi - t))


class FixedThetaLine(Feature):
    """A straight line at fixed theta, parametrised by the anchor contact's perimeter p.

    kind ``edge-class0`` (ee, eq. 18: theta = theta_ee, p of the moving edge's cw vertex
    along the fixed edge) or ``edge-parallel`` (two contacts with parallel normals, e.g. the
    diagonal wedge: theta* from their consistency). ``params`` replaces theta by theta* and
    projects T orthogonally onto the line; ``project`` returns theta* on the 2 pi branch
    nearest the pose's theta; ``point`` returns theta* in [-pi, pi).
    """

    dimension = 1
    param_names = ("p",)

    def __init__(self, table, contacts, geoms, theta, anchor, kind):
        super().__init__(table, contacts, geoms)
        self.kind = kind
        self.theta = float(theta)
        self.anchor = anchor.contact
        tr = trig(self.theta)
        self._n = (tr @ anchor.rows_n[0])[0]
        self._d = float((tr @ anchor.rows_k[0])[0])
        self._e = (tr @ anchor.p_e)[0]
        self._f = float((tr @ anchor.p_f)[0])
        self.p_len = anchor.p_len

    def params(self, q):
        q = as_poses(q)
        return (q[:, :2] @ self._e + self._f)[:, None]

    def point(self, u):
        p = np.asarray(u, dtype=float).reshape(-1)
        t = self._d * self._n[None, :] + (p - self._f)[:, None] * self._e[None, :]
        return np.column_stack([t, np.full(len(p), self.theta)])

    def project(self, q):
        q = as_poses(q)
        out = self.point(self.params(q))
        out[:, 2] = unwrap_to(out[:, 2], q[:, 2])
        return out

    def point_and_tangent(self, u):
        """Configurations q (N, 3) at parameters u (N, 1) and dq/dp (N, 3), constant on a line."""
        q = self.point(u)
        return q, np.repeat(np.r_[self._e, 0.0][None, :], len(q), axis=0)

    def valid_intervals(self):
        """The p interval [(lo, hi)] where validity >= 0 (every perimeter parameter is linear in p), or []."""
        if self.angle_margin(self.theta)[0] < 0:
            return []
        q = self.point(np.array([[0.0], [1.0]]))
        p = self.p_values(q[:, :2], q[:, 2])  # (2, P): p_i at line p = 0 and p = 1
        lo, hi = -np.inf, np.inf
        for b, a, length in zip(p[0], p[1] - p[0], self._pl, strict=True):
            if abs(a) < 1e-15:
                if not 0 <= b <= length:
                    return []
                continue
            ends = sorted(((0 - b) / a, (length - b) / a))
            lo, hi = max(lo, ends[0]), min(hi, ends[1])
        return [(float(lo), float(hi))] if lo <= hi else []

    def valid_intervals_near(self, p):
        """valid_intervals(): there is at most one."""
        return self.valid_intervals()
