"""Force-reference control (the paper's force references): a small force along each c-surface
normal of the segment's contact set, stiff impedance along the tangent directions.

Generalised force tau = W (k P_t e + k_n P_n e) + D de - F sum_r grad g_r, with W = diag(1, 1,
rho^2) the configuration metric, P_n the W-orthogonal projector onto the span of the contact
normals grad g_r (signed-distance rows, > 0 outside), P_t = I - P_n. The weak normal spring
k_n bounds the drift where a modeled contact is not there.
"""

import numpy as np

from apo_cspace.constraints import residual_and_jacobian

DISTANCE_ROW = {"ve": 0, "ev": 0, "ee": 1}  # the signed-distance row of each contact kind (vv: none)


def contact_normals(table, contacts, q):
    """Unit-xy normals (R, 3) in (x, y, theta) of the distance rows of contacts at q (3,)."""
    rows = []
    for c in sorted(contacts):
        r = DISTANCE_ROW.get(c.kind)
        if r is None:
            continue
        _, jac = residual_and_jacobian(table, c, q[None, :])
        n = jac[0, r]
        nxy = np.hypot(n[0], n[1])
        if nxy > 1e-9:
            rows.append(n / nxy)
    return np.array(rows).reshape(-1, 3)


class HybridController:
    """Computes the joint torques of the force-reference mode for one scene."""

    def __init__(self, table, settings, masses):
        self.table, self.s = table, settings
        rho = table.m_radius
        self.w = np.array([1.0, 1.0, rho**2])
        self.k = settings.stiffness_n_m
        self.kn = settings.normal_stiffness_n_m
        self.d = 2 * settings.damping_ratio * np.sqrt(self.k * self.w * np.asarray(masses))
        self._cache = (None, None)

    def normals(self, contacts, q_ref):
        return contact_normals(self.table, contacts, q_ref) if contacts else np.zeros((0, 3))

    def torque(self, contacts, q_ref, qd_ref, q, qd):
        e, de = q_ref - q, qd_ref - qd
        n = self.normals(contacts, q_ref)
        if len(n) == 0:
            return self.w * self.k * e + self.d * de
        winv = 1.0 / self.w
        a = (n * winv) @ n.T
        pn = (winv[:, None] * n.T) @ np.linalg.pinv(a) @ n  # (3, 3) W-orthogonal projector
        en = pn @ e
        tau = self.w * (self.k * (e - en) + self.kn * en) + self.d * de
        return tau - self.s.normal_force_n * n.sum(axis=0)
