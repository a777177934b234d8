"""Per-contact geometry in the form every c-space feature is built from.

At fixed theta each contact is linear in the translation T = (x, y) (cspace-math.md 1.4):
``n(theta) . T = d(theta)``, with ``n = N0 + cos(theta) N1 + sin(theta) N2`` and
``d = k0 + k1 cos(theta) + k2 sin(theta)``. A row is stored as the coefficient arrays
``N (3, 2)`` and ``k (3,)`` so any number of rows evaluate with one matrix product.
The perimeter parameter of a contact is linear in T the same way, ``p = E(theta) . T + F(theta)``.
ve and ev contacts give one row, vv two (x and y), ee one row (the ve row of the moving
edge's cw vertex) plus ``theta = theta_ee``.
"""

from dataclasses import dataclass

import numpy as np

from apo_cspace.features.base import InfeasibleContactSet, wrap

_ZERO2 = np.zeros(2)


def _j(v):
    """v rotated by +90 degrees: R(theta) v = cos(theta) v + sin(theta) J v."""
    return np.array([-v[1], v[0]])


@dataclass(frozen=True)
class ContactGeometry:
    """Rows, perimeter map and theta applicability interval of one contact."""

    contact: object
    rows_n: np.ndarray  # (r, 3, 2) normal coefficients per row
    rows_k: np.ndarray  # (r, 3) offset coefficients per row
    theta_fixed: float | None  # theta_ee for ee, else None
    p_e: np.ndarray | None  # (3, 2) coefficients of E(theta), or None (vv: no perimeter range)
    p_f: np.ndarray | None  # (3,) coefficients of F(theta)
    p_len: float  # p must lie in [0, p_len]
    centre: float | None  # applicability interval theta in [centre - half, centre + half] (mod 2 pi)
    half: float | None


def _vertex_turn(alpha_in, alpha_out):
    """Exterior (turning) angle at a vertex from its incoming and outgoing edge directions."""
    return float(wrap(alpha_out - alpha_in))


def _ve_parts(table, i, j):
    a = table.mv[i]
    n = table.f_normal[j]
    e = table.f_dir[j]
    p0 = table.fv[table.f_start[j]]
    rows_n = np.array([[n, _ZERO2, _ZERO2]])
    rows_k = np.array([[n @ p0, -(n @ a), -(n @ _j(a))]])
    p_e = np.array([e, _ZERO2, _ZERO2])
    p_f = np.array([-(e @ p0), e @ a, e @ _j(a)])
    return rows_n, rows_k, p_e, p_f


def contact_geometry(table, contact):
    """ContactGeometry of one Contact; InfeasibleContactSet if it can never be a proper contact."""
    kind = contact.kind
    try:
        mk, i = table.index(contact.moving)
        fk, j = table.index(contact.fixed)
    except KeyError as e:
        raise InfeasibleContactSet(f"{contact}: unknown feature {e.args[0]!r}") from None
    want = {"ve": ("mv", "fe"), "ev": ("me", "fv"), "vv": ("mv", "fv"), "ee": ("me", "fe")}.get(kind)
    if want is None:
        raise InfeasibleContactSet(f"{contact}: unknown contact kind {kind!r}")
    if (mk, fk) != want:
        raise InfeasibleContactSet(f"{contact}: a {kind} contact needs a moving {want[0]} and a fixed {want[1]}")
    n_m = len(table.mv)
    if kind == "ve":
        if not table.m_convex[i]:
            raise InfeasibleContactSet(f"{contact}: moving vertex is reflex, it cannot touch an edge")
        rows_n, rows_k, p_e, p_f = _ve_parts(table, i, j)
        ext = _vertex_turn(table.m_alpha[(i - 1) % n_m], table.m_alpha[i])
        # theta in [beta_f + pi/2 - eta_out, beta_f + pi/2 - eta_in], eta = alpha - pi/2 (note 2)
        lo = table.f_beta[j] - table.m_alpha[i] + np.pi
        return ContactGeometry(contact, rows_n, rows_k, None, p_e, p_f, float(table.f_len[j]), lo + ext / 2, ext / 2)
    if kind == "ev":
        if not table.fv_convex[j]:
            raise InfeasibleContactSet(f"{contact}: fixed vertex is reflex, it cannot touch an edge")
        nb = table.m_normal[i]
        u = table.m_dir[i]
        a = table.mv[table.m_start[i]]
        b = table.fv[j]
        rows_n = np.array([[_ZERO2, nb, _j(nb)]])
        rows_k = np.array([[-(nb @ a), nb @ b, _j(nb) @ b]])
        p_e = np.array([_ZERO2, -u, -_j(u)])
        p_f = np.array([-(u @ a), u @ b, _j(u) @ b])
        k_in, k_out = _fixed_vertex_edges(table, j)
        ext = _vertex_turn(table.f_beta[k_in], table.f_beta[k_out])
        # theta in [zeta_in - alpha_m - pi/2, zeta_out - alpha_m - pi/2], zeta = beta - pi/2 (note 2)
        lo = table.f_beta[k_in] - table.m_alpha[i] - np.pi
        return ContactGeometry(contact, rows_n, rows_k, None, p_e, p_f, float(table.m_len[i]), lo + ext / 2, ext / 2)
    if kind == "vv":
        a = table.mv[i]
        b = table.fv[j]
        ex, ey = np.array([1.0, 0.0]), np.array([0.0, 1.0])
        rows_n = np.array([[ex, _ZERO2, _ZERO2], [ey, _ZERO2, _ZERO2]])
        rows_k = np.array([[b[0], -a[0], a[1]], [b[1], -a[1], -a[0]]])
        ext_m = _vertex_turn(table.m_alpha[(i - 1) % n_m], table.m_alpha[i])
        k_in, k_out = _fixed_vertex_edges(table, j)
        ext_f = _vertex_turn(table.f_beta[k_in], table.f_beta[k_out])
        width = ext_m + ext_f
        if width <= 0:
            raise InfeasibleContactSet(f"{contact}: the two vertex wedges overlap at every theta")
        # The rotated moving wedge [theta + alpha_out, +interior_m] must fit in the complement
        # of the fixed wedge [beta_out, +interior_f]; interior = pi - exterior.
        lo = table.f_beta[k_out] + (np.pi - ext_f) - table.m_alpha[i]
        return ContactGeometry(contact, rows_n, rows_k, None, None, None, np.inf, lo + width / 2, width / 2)
    # ee: anti-parallel and flush; p of the moving edge's cw vertex along the fixed edge.
    v = table.m_start[i]
    rows_n, rows_k, p_e, p_f = _ve_parts(table, v, j)
    theta_ee = float(wrap(table.f_beta[j] - table.m_alpha[i] + np.pi))
    p_len = float(table.f_len[j] + table.m_len[i])
    return ContactGeometry(contact, rows_n, rows_k, theta_ee, p_e, p_f, p_len, None, None)


def _fixed_vertex_edges(table, j):
    k_in = int(np.flatnonzero(table.f_end == j)[0])
    k_out = int(np.flatnonzero(table.f_start == j)[0])
    return k_in, k_out
