"""Contact constraint functions g(q) and their Jacobians, vectorized over poses.

Each contact contributes scalar rows: ve and ev one (a signed distance, > 0 outside,
0 in contact, < 0 penetrating), vv two (the vertex-vertex offset), ee two (the angle
residual scaled by the part's radius, and the signed distance of the moving edge's cw
vertex from the fixed edge line). Rows are in metres so one weighting serves all kinds.
"""

import numpy as np


def _rot(theta):
    return np.cos(theta), np.sin(theta)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def contact_rows(table, contact):
    """Number of constraint rows a contact contributes."""
    return 1 if contact.kind in ("ve", "ev") else 2


def residual_and_jacobian(table, contact, poses):
    """g (N, r) and dg/dq (N, r, 3) of one contact at poses (N, 3)."""
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    x, y, th = q[:, 0], q[:, 1], q[:, 2]
    c, s = _rot(th)
    kind = contact.kind
    if kind == "ve":
        i = table.index(contact.moving)[1]
        j = table.index(contact.fixed)[1]
        return _ve(table, i, j, x, y, c, s)
    if kind == "ev":
        i = table.index(contact.moving)[1]
        j = table.index(contact.fixed)[1]
        a = table.mv[table.m_start[i]]
        nb = table.m_normal[i]
        b = table.fv[j]
        nw = np.stack([c * nb[0] - s * nb[1], s * nb[0] + c * nb[1]], axis=1)
        dnw = np.stack([-s * nb[0] - c * nb[1], c * nb[0] - s * nb[1]], axis=1)
        ra = np.stack([c * a[0] - s * a[1], s * a[0] + c * a[1]], axis=1)
        dra = np.stack([-s * a[0] - c * a[1], c * a[0] - s * a[1]], axis=1)
        rel = b[None, :] - np.stack([x, y], axis=1) - ra
        g = np.sum(nw * rel, axis=1)
        jac = np.stack([-nw[:, 0], -nw[:, 1], np.sum(dnw * rel, axis=1) - np.sum(nw * dra, axis=1)], axis=1)
        return g[:, None], jac[:, None, :]
    if kind == "vv":
        i = table.index(contact.moving)[1]
        j = table.index(contact.fixed)[1]
        a = table.mv[i]
        b = table.fv[j]
        gx = x + c * a[0] - s * a[1] - b[0]
        gy = y + s * a[0] + c * a[1] - b[1]
        one, zero = np.ones_like(x), np.zeros_like(x)
        jac = np.stack(
            [np.stack([one, zero, -s * a[0] - c * a[1]], axis=1), np.stack([zero, one, c * a[0] - s * a[1]], axis=1)],
            axis=1,
        )
        return np.stack([gx, gy], axis=1), jac
    if kind == "ee":
        i = table.index(contact.moving)[1]
        j = table.index(contact.fixed)[1]
        rho = table.m_radius
        ga = rho * _wrap(th + table.m_alpha[i] - table.f_beta[j] - np.pi)
        jac_a = np.stack([np.zeros_like(x), np.zeros_like(x), np.full_like(x, rho)], axis=1)
        gd, jac_d = _ve(table, table.m_start[i], j, x, y, c, s)
        return np.stack([ga, gd[:, 0]], axis=1), np.concatenate([jac_a[:, None, :], jac_d], axis=1)
    raise ValueError(f"unknown contact kind {kind!r}")


def _ve(table, i, j, x, y, c, s):
    a = table.mv[i]
    n = table.f_normal[j]
    p = table.fv[table.f_start[j]]
    vx = x + c * a[0] - s * a[1] - p[0]
    vy = y + s * a[0] + c * a[1] - p[1]
    g = n[0] * vx + n[1] * vy
    dth = n[0] * (-s * a[0] - c * a[1]) + n[1] * (c * a[0] - s * a[1])
    jac = np.stack([np.full_like(x, n[0]), np.full_like(x, n[1]), dth], axis=1)
    return g[:, None], jac[:, None, :]


def stack_constraints(table, contacts, poses):
    """Residuals (N, R) and Jacobians (N, R, 3) of a whole contact set, rows in sorted contact order."""
    parts = [residual_and_jacobian(table, c, poses) for c in sorted(contacts)]
    n = np.atleast_2d(poses).shape[0]
    if not parts:
        return np.zeros((n, 0)), np.zeros((n, 0, 3))
    return np.concatenate([p[0] for p in parts], axis=1), np.concatenate([p[1] for p in parts], axis=1)
