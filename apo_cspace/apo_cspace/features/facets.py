"""ve and ev facets (dimension 2, parameters (p, theta)), eqs (7)-(12) and (16)-(17), (22)."""

import numpy as np

from apo_cspace.features.base import Feature, as_poses, trig


class Facet(Feature):
    """One ve or ev contact. At fixed theta the facet is the line n(theta).T = d(theta).

    ``params`` is the exact orthogonal projection within the theta-slice (eq. 11 / 22):
    p = E(theta).T + F(theta), theta kept. ``point`` is eq. (7)-(8) / (17):
    T = d n + (p - F) E, using that n and E are orthonormal.
    """

    dimension = 2
    param_names = ("p", "theta")

    def __init__(self, table, contacts, geom, geoms=None):
        super().__init__(table, contacts, geoms if geoms is not None else [geom])
        self.kind = "facet-" + geom.contact.kind
        self._n = geom.rows_n[0]
        self._k = geom.rows_k[0]
        self._e = geom.p_e
        self._f = geom.p_f
        self.p_len = geom.p_len

    def params(self, q):
        q = as_poses(q)
        tr = trig(q[:, 2])
        e = tr @ self._e
        p = np.sum(e * q[:, :2], axis=1) + tr @ self._f
        return np.stack([p, q[:, 2]], axis=1)

    def point(self, u):
        u = as_poses(u)
        tr = trig(u[:, 1])
        n, e = tr @ self._n, tr @ self._e
        d, f = tr @ self._k, tr @ self._f
        t = d[:, None] * n + (u[:, 0] - f)[:, None] * e
        return np.column_stack([t, u[:, 1]])
