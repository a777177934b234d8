"""General numerical projection onto any contact set's constraint manifold (Gauss-Newton).

Used to cross-check the analytic c-space forms and as the fallback where a form is singular.
The metric is d^2 = dx^2 + dy^2 + (rho * dtheta)^2 with rho the part's largest vertex radius.
"""

from dataclasses import dataclass

import numpy as np

from apo_cspace.constraints import stack_constraints


@dataclass
class NumericProjection:
    poses: np.ndarray  # (N, 3) projected configurations
    converged: np.ndarray  # (N,) bool: residual below tol
    residual: np.ndarray  # (N,) max |g| at the result (m)
    iterations: int


def project_numeric(table, contacts, poses, keep_theta=False, tol=1e-12, max_iter=50):
    """Weighted-nearest configurations on {g = 0} of ``contacts`` to each pose (N, 3).

    ``keep_theta`` moves only x, y (the paper's in-slice projection; impossible for sets
    that fix theta, which then report converged=False). Rank-deficient systems (parallel
    constraint normals) use the pseudo-inverse, so they still reach the manifold when it
    is reachable.
    """
    q0 = np.atleast_2d(np.asarray(poses, dtype=float)).copy()
    rho = table.m_radius
    minv = np.array([1.0, 1.0, 0.0 if keep_theta else 1.0 / rho**2])
    q = q0.copy()
    iterations = 0
    for iterations in range(1, max_iter + 1):  # noqa: B007 (used after the loop)
        g, jac = stack_constraints(table, contacts, q)
        if g.shape[1] == 0:
            break
        # Linearise g(q) ~ g(q_k) + J (q - q_k) = 0 and take the M-weighted min-norm step from q0.
        rhs = g + np.einsum("nrk,nk->nr", jac, q0 - q)
        jm = jac * minv[None, None, :]
        a = np.einsum("nrk,nsk->nrs", jm, jac)
        lam = np.einsum("nrs,ns->nr", np.linalg.pinv(a, rcond=1e-10), rhs)
        q_new = q0 - np.einsum("nrk,nr->nk", jm, lam)
        step = np.max(np.abs(q_new - q))
        q = q_new
        if step < tol:
            break
    g, _ = stack_constraints(table, contacts, q)
    res = np.max(np.abs(g), axis=1) if g.shape[1] else np.zeros(len(q))
    return NumericProjection(q, res < 1e-9, res, iterations)


def config_distance(a, b, rho):
    """The metric of Error (13) with a theta length scale: sqrt(dx^2 + dy^2 + (rho dtheta)^2)."""
    d = np.atleast_2d(a) - np.atleast_2d(b)
    return np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (rho * d[:, 2]) ** 2)
