"""1-D c-space edges: theta-parametrised pairs (classes 1-3, vv) and lines at a fixed theta (class 0, parallel)."""

import numpy as np

from apo_cspace.features.base import Feature, as_poses, trig, unwrap_to

# Cramer's determinant below this is a pole of a class-3 edge (moving edge parallel to the
# fixed edge): the solution runs off to infinity there, clamping keeps it finite and far.
DET_FLOOR = 1e-12


def eval_rows(rows_n, rows_k, theta):
    """Row normals (N, R, 2) and offsets (N, R) at theta (N,)."""
    tr = trig(theta)
    return np.einsum("nj,rjk->nrk", tr, rows_n), tr @ rows_k.T


def solve_pair(rows_n, rows_k, theta):
    """Translations T (N, 2) solving two rows n_i(theta).T = d_i(theta) by Cramer's rule, and det D (N,)."""
    n, d = eval_rows(rows_n, rows_k, theta)
    det = n[:, 0, 0] * n[:, 1, 1] - n[:, 0, 1] * n[:, 1, 0]
    safe = np.where(np.abs(det) < DET_FLOOR, np.where(det < 0, -DET_FLOOR, DET_FLOOR), det)
    tx = (d[:, 0] * n[:, 1, 1] - d[:, 1] * n[:, 0, 1]) / safe
    ty = (n[:, 0, 0] * d[:, 1] - n[:, 1, 0] * d[:, 0]) / safe
    return np.stack([tx, ty], axis=1), det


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

    def determinant(self, theta):
        """Cramer's determinant D(theta) (N,): zero at a pole."""
        return solve_pair(self._rows_n, self._rows_k, np.asarray(theta, dtype=float).reshape(-1))[1]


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
