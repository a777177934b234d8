"""c-space vertices (dimension 0): isolated configurations where three or more constraints meet."""

import numpy as np

from apo_cspace.features.base import Feature, as_poses, wrap


class Vertex(Feature):
    """One configuration, or a few isolated solutions of the same contact set.

    ``candidates`` (K, 3) are sorted best first (largest validity margin); ``point`` returns
    the first, ``project(q)`` the candidate nearest each pose in the metric
    dx^2 + dy^2 + (rho dtheta)^2, with theta on the pose's 2 pi branch.
    """

    kind = "vertex"
    dimension = 0
    param_names = ()

    def __init__(self, table, contacts, geoms, candidates):
        super().__init__(table, contacts, geoms)
        self.candidates = np.atleast_2d(np.asarray(candidates, dtype=float))
        self.q = self.candidates[0].copy()

    def params(self, q):
        return np.zeros((len(as_poses(q)), 0))

    def point(self, u):
        u = np.asarray(u, dtype=float)
        n = u.shape[0] if u.ndim == 2 else 1
        return np.repeat(self.q[None, :], n, axis=0)

    def project(self, q):
        q = as_poses(q)
        c = self.candidates
        dth = wrap(q[:, None, 2] - c[None, :, 2])
        d2 = (q[:, None, 0] - c[None, :, 0]) ** 2 + (q[:, None, 1] - c[None, :, 1]) ** 2 + (self.rho * dth) ** 2
        k = np.argmin(d2, axis=1)
        out = c[k].copy()
        out[:, 2] = q[:, 2] - dth[np.arange(len(q)), k]
        return out
