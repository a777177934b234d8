"""The Feature interface shared by every c-space feature class, and its validity margins."""

import numpy as np

from apo_cspace.constraints import stack_constraints

EINSUM_MAX = 32  # trig_rows: einsum up to this many thetas, the written-out sums beyond


class InfeasibleContactSet(ValueError):
    """The contact set defines no c-space feature (contradictory, overdetermined or never applicable)."""


def wrap(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def unwrap_to(theta, ref):
    """theta shifted by a multiple of 2 pi to lie nearest ref (element-wise)."""
    return theta + 2 * np.pi * np.round((ref - theta) / (2 * np.pi))


def as_poses(q):
    """(N, 3) float array from one pose or many."""
    return np.atleast_2d(np.asarray(q, dtype=float))


class Feature:
    """A c-space obstacle feature of one contact set, vectorized over poses.

    Attributes: ``contacts`` (frozenset of Contact), ``dimension`` (3 free, 2 facet, 1 edge,
    0 vertex), ``kind`` (e.g. ``"facet-ve"``, ``"edge-class3"``), ``param_names``.
    ``params(q) (N, 3) -> u (N, d)`` is the inverse map (the paper's projection in parameter
    form), ``point(u) (N, d) -> q (N, 3)`` the forward map, ``project(q)`` their composition.
    """

    kind = "feature"
    dimension = 3
    param_names = ()
    # Other branches of the same contact set (e.g. the second theta* of a parallel pair when
    # both are applicable): separate Features, each self-consistent. See nearest_branch.
    alternatives = ()

    def __init__(self, table, contacts, geoms):
        self.table = table
        self.contacts = frozenset(contacts)
        self.rho = float(table.m_radius)
        self.geoms = tuple(geoms)
        ranged = [g for g in self.geoms if g.p_e is not None]
        self._pe = np.array([g.p_e for g in ranged]).reshape(-1, 3, 2)
        self._pf = np.array([g.p_f for g in ranged]).reshape(-1, 3)
        self._pl = np.array([g.p_len for g in ranged], dtype=float)
        angled = [g for g in self.geoms if g.centre is not None]
        self._centre = np.array([g.centre for g in angled], dtype=float)
        self._half = np.array([g.half for g in angled], dtype=float)

    @property
    def n_params(self):
        return len(self.param_names)

    def params(self, q):
        """Inverse map: parameters (N, d) of the projections of poses q (N, 3)."""
        raise NotImplementedError

    def point(self, u):
        """Forward map: configurations (N, 3) at parameters u (N, d)."""
        raise NotImplementedError

    def project(self, q):
        """The paper's projection of poses (N, 3) onto the feature: point(params(q))."""
        return self.point(self.params(q))

    def residual(self, q):
        """Constraint residuals g (N, R) of the contact set at poses q (metres)."""
        return stack_constraints(self.table, self.contacts, as_poses(q))[0]

    def validity(self, q_or_u):
        """Margin (N,) in metres, >= 0 inside the validity range.

        Takes poses (N, 3), which are projected first, or parameters (N, d). The margin is
        the smallest of: p and L - p of every perimeter parameter, and rho times the angular
        distance of theta to the ends of every contact's applicability interval.
        """
        a = np.asarray(q_or_u, dtype=float)
        a = a.reshape(1, -1) if a.ndim == 1 else a
        if a.shape[1] == 3 and self.n_params != 3:
            return self.margin_on(self.project(a))
        return self.margin_on(self.point(a))

    def margin_on(self, q):
        """Validity margin (N,) of configurations q that lie on the feature."""
        q = as_poses(q)
        return np.minimum(self._p_margin(q[:, :2], q[:, 2]), self.angle_margin(q[:, 2]))

    def margin_at(self, q):
        """margin_on of one configuration q (3,), as a float.

        The same arithmetic on Python floats, in the order numpy's sums take (so the same
        value, checked bitwise): on one pose numpy's per-call cost was most of margin_on.
        """
        x, y, theta = (float(v) for v in q)
        return min(self._p_margin_at(x, y, theta), self.angle_margin_at(theta))

    def _p_margin_at(self, x, y, theta):
        if not len(self._pl):
            return np.inf
        tr = trig(theta)
        c, s = float(tr[0, 1]), float(tr[0, 2])
        out = np.inf
        # tr @ pf.T stays numpy's product: its rounding is not a plain sum's
        for (e0, e1, e2), f, length in zip(self._pe.tolist(), (tr @ self._pf.T)[0].tolist(), self._pl.tolist(), strict=True):
            p = (e0[0] + c * e1[0] + s * e2[0]) * x + (e0[1] + c * e1[1] + s * e2[1]) * y + f
            m = p if p < length - p else length - p
            if m != m:  # NaN (np.minimum and .min propagate it; _p_margin maps it to -inf)
                return -np.inf
            out = min(out, m)
        return out

    def angle_margin_at(self, theta):
        """angle_margin of one theta, as a float (the same value)."""
        if not len(self._centre):
            return np.inf
        theta = float(theta)
        off = [abs((theta - c + np.pi) % (2 * np.pi) - np.pi) for c in self._centre.tolist()]
        return self.rho * min(h - o for h, o in zip(self._half.tolist(), off, strict=True))

    def p_values(self, t, theta):
        """Perimeter parameters (N, P) of the ranged contacts at translations t (N, 2) and theta (N,)."""
        tr = trig(theta)
        return dot_rows(trig_rows(tr, self._pe), t) + tr @ self._pf.T

    def _p_margin(self, t, theta):
        if not len(self._pl):
            return np.full(len(t), np.inf)
        p = self.p_values(t, theta)
        m = np.minimum(p, self._pl[None, :] - p).min(axis=1)
        m[np.isnan(m)] = -np.inf
        return m

    def angle_margin(self, theta):
        """rho times the smallest angular distance (N,) of theta inside the applicability intervals."""
        theta = np.asarray(theta, dtype=float).reshape(-1)
        if not len(self._centre):
            return np.full(len(theta), np.inf)
        off = np.abs(wrap(theta[:, None] - self._centre[None, :]))
        return self.rho * (self._half[None, :] - off).min(axis=1)

    def __repr__(self):
        names = ", ".join(str(c) for c in sorted(self.contacts)) or "free"
        return f"<{type(self).__name__} {self.kind} dim {self.dimension}: {names}>"


def nearest_branch(feature, poses):
    """The branch (``feature`` or one of its ``alternatives``) nearest to poses (N, 3).

    Nearest = smallest median metric distance dx^2 + dy^2 + (rho dtheta)^2 between the poses
    and their projections. A feature without alternatives is returned as is.
    """
    if not feature.alternatives:
        return feature
    q = as_poses(poses)
    branches = (feature, *feature.alternatives)
    cost = []
    for f in branches:
        d = f.project(q) - q
        cost.append(np.median(d[:, 0] ** 2 + d[:, 1] ** 2 + (f.rho * d[:, 2]) ** 2))
    return branches[int(np.argmin(cost))]


def trig(theta):
    """(N, 3) array [1, cos theta, sin theta] that every coefficient form multiplies."""
    theta = np.asarray(theta, dtype=float).reshape(-1)
    out = np.empty((len(theta), 3))  # filled column by column: np.stack costs more than the trig on a few thetas
    out[:, 0] = 1.0
    np.cos(theta, out=out[:, 1])
    np.sin(theta, out=out[:, 2])
    return out


def trig_rows(tr, coef):
    """sum_j tr[:, j] coef[:, j] (N, R, 2) for coefficients coef (R, 3, 2) and tr = trig(theta) (N, 3).

    The sums np.einsum("nj,rjk->nrk", tr, coef) forms, in its order (the same values, checked
    bitwise): einsum itself on a few thetas, where it is cheaper, and on more the sums written
    out along theta (einsum takes 70 us on a 721-theta grid times two rows, this 10 us).
    """
    if len(tr) <= EINSUM_MAX:
        return np.einsum("nj,rjk->nrk", tr, coef)
    k = coef.transpose(1, 0, 2).reshape(3, -1, 1)  # (3, R * 2, 1): one row per output component
    out = k[0] + tr[None, :, 1] * k[1] + tr[None, :, 2] * k[2]  # (R * 2, N)
    return out.T.reshape(len(tr), len(coef), 2)


def dot_rows(e, t):
    """sum_k e[:, :, k] t[:, k] (N, R) for vectors e (N, R, 2) and t (N, 2): np.einsum("nrk,nk->nr")'s
    values (checked bitwise), einsum itself on a few rows, the written-out sums on many."""
    if len(e) <= EINSUM_MAX:
        return np.einsum("nrk,nk->nr", e, t)
    return e[:, :, 0] * t[:, None, 0] + e[:, :, 1] * t[:, None, 1]
