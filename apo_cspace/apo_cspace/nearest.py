"""Nearest point of a feature to observations in the full (x, y, theta) metric.

The paper's projection (eq. 9-12) keeps the observed theta. On a facet that is nearly
the nearest point, but on a theta-parametrised edge it is not: near the class-3 pole
(a slightly tilted peg in two-point contact) a 0.5 deg theta error moves the projected
(x, y) by millimetres. Selection and fitting therefore refine the paper's projection
to the nearest point, d^2 = dx^2 + dy^2 + (rho dtheta)^2, by damped Gauss-Newton on the
feature's own parameters (the forward map is analytic; its Jacobian is taken by
central differences).
"""

import numpy as np

ITERATIONS = 4
STEP = 1e-7  # finite-difference step in parameter units (m or rad)
MAX_THETA_STEP = 0.05  # rad per iteration, keeps the iteration on its branch near poles


def nearest_params(feature, q, iterations=ITERATIONS):
    """Parameters (N, d) of the metric-nearest points of ``feature`` to poses q (N, 3)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    u = np.asarray(feature.params(q), dtype=float).reshape(len(q), -1)
    d = u.shape[1]
    if d == 0 or feature.dimension == 3:
        return u
    w = np.array([1.0, 1.0, feature.table.m_radius])
    names = tuple(feature.param_names)
    if d == 1 and hasattr(feature, "point_and_tangent"):
        return _nearest_on_curve(feature, q, u, w, MAX_THETA_STEP if names[0] == "theta" else np.inf, iterations)
    limit = np.array([MAX_THETA_STEP if n == "theta" else np.inf for n in names])
    for _ in range(iterations):
        f = feature.point(u)
        r = (f - q) * w
        r[:, 2] = _wrap(f[:, 2] - q[:, 2]) * w[2]
        jac = np.empty((len(q), 3, d))
        for j in range(d):
            e = np.zeros(d)
            e[j] = STEP
            diff = feature.point(u + e) - feature.point(u - e)
            jac[:, :, j] = diff * w / (2 * STEP)
        jtj = np.einsum("nki,nkj->nij", jac, jac) + 1e-12 * np.eye(d)
        jtr = np.einsum("nki,nk->ni", jac, r)
        delta = -np.linalg.solve(jtj, jtr[..., None])[..., 0]
        delta = np.clip(delta, -limit, limit)
        ok = np.all(np.isfinite(delta), axis=1)
        u = np.where(ok[:, None], u + np.where(ok[:, None], delta, 0.0), u)
        if np.max(np.abs(np.where(ok[:, None], delta, 0.0))) < 1e-10:
            break
    return u


def _nearest_on_curve(feature, q, u, w, limit, iterations):
    """nearest_params for a 1-D feature with an analytic tangent: scalar Gauss-Newton steps.

    The same steps as the general loop, with the reductions as ufunc calls: on the one-point
    calls of transition placement numpy's per-call overhead is most of the cost.
    """
    u = u[:, 0].copy()
    q_theta = q[:, 2]
    for _ in range(iterations):
        f, df = feature.point_and_tangent(u[:, None])
        r = (f - q) * w
        r[:, 2] = _wrap(f[:, 2] - q_theta) * w[2]
        jw = df * w
        delta = -np.add.reduce(jw * r, axis=1) / (np.add.reduce(jw * jw, axis=1) + 1e-12)
        delta = np.minimum(np.maximum(delta, -limit), limit)  # np.clip, without its dispatch
        delta[~np.isfinite(delta)] = 0.0
        u += delta
        if np.abs(delta).max() < 1e-10:
            break
    return u[:, None]


def nearest(feature, q):
    """Metric-nearest configurations (N, 3) on ``feature`` to poses q (N, 3)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if feature.dimension == 3:
        return q.copy()
    if feature.dimension == 0:
        return feature.project(q)
    return feature.point(nearest_params(feature, q))


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi

