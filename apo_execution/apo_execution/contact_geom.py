"""Contact normals in configuration space, their extent, and the position-mode standoff.

A contact's normal is the gradient of its signed-distance row (apo_cspace.constraints; > 0
outside): unit in (x, y), with the lever arm in theta. A contact is *active* at q when its
features overlap along the edge (within ``margin_m``); the force-reference mode pushes only
along active normals.
"""

import numpy as np

from apo_cspace.constraints import residual_and_jacobian

DISTANCE_ROW = {"ve": 0, "ev": 0, "ee": 1}  # the signed-distance row of each kind (vv: none)


def _rot(th):
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def _param(p, a, b):
    d = b - a
    return float(np.dot(p - a, d) / np.dot(d, d)), float(np.linalg.norm(d))


def active(table, contact, q, margin_m=0.0):
    """True when the contact's features overlap at q (x, y, theta) within margin_m."""
    kind = contact.kind
    i = table.index(contact.moving)[1]
    j = table.index(contact.fixed)[1]
    r, pos = _rot(q[2]), np.asarray(q[:2])
    if kind == "vv":
        return True
    if kind == "ev":  # fixed vertex j along moving edge i (body frame)
        b = r.T @ (table.fv[j] - pos)
        s, n = _param(b, table.mv[table.m_start[i]], table.mv[table.m_end[i]])
        return -margin_m / n <= s <= 1 + margin_m / n
    a, b = table.fv[table.f_start[j]], table.fv[table.f_end[j]]
    if kind == "ve":
        s, n = _param(r @ table.mv[i] + pos, a, b)
        return -margin_m / n <= s <= 1 + margin_m / n
    s0, n = _param(r @ table.mv[table.m_start[i]] + pos, a, b)  # ee: overlap of the two edges
    s1, _ = _param(r @ table.mv[table.m_end[i]] + pos, a, b)
    return min(max(s0, s1), 1.0) - max(min(s0, s1), 0.0) > -margin_m / n


def distance_rows(table, contacts, q):
    """Signed distances (R,) and unit-xy normals (R, 3) of the contacts' distance rows at q."""
    g, rows = [], []
    for c in sorted(contacts):
        r = DISTANCE_ROW.get(c.kind)
        if r is None:
            continue
        res, jac = residual_and_jacobian(table, c, np.asarray(q, float)[None, :])
        n = jac[0, r]
        nxy = np.hypot(n[0], n[1])
        if nxy > 1e-9:
            rows.append(n / nxy)
            g.append(res[0, r] / nxy)
    return np.array(g), np.array(rows).reshape(-1, 3)


def normals(table, contacts, q, margin_m=None):
    """Normals (R, 3) of the distance rows of contacts at q; only active ones if margin_m is set."""
    if margin_m is not None:
        contacts = [c for c in contacts if active(table, c, q, margin_m)]
    return distance_rows(table, contacts, q)[1]


NEAR_M = 1e-3  # the next segment's surfaces count where a sample is within this of them
PASSES = 3
MAX_MOVE = 5.0  # standoffs: a longer move is no standoff but a conflict between surfaces


def standoff_path(table, path, distance_m):
    """Path samples (n, 3) kept ``distance_m`` off the modeled surfaces.

    A sample of a contact segment moves so each of its contacts is exactly distance_m away
    (min W-norm step); any sample also keeps distance_m from the next segment's contact
    surfaces where it is nearer than that (within NEAR_M: the approach to a contact the
    model says is made next) and their features overlap (a peg above a hole is beyond the
    infinite line of the hole's wall, not near the wall). Free samples far from contacts are
    unchanged, and no sample moves more than MAX_MOVE standoffs.
    """
    q = path.q.copy()
    if distance_m <= 0 or not path.segments:
        return q
    winv = np.array([1.0, 1.0, 1.0 / table.m_radius**2])
    segs = path.segments
    for i in range(len(q)):
        k = int(path.segment_of[i])
        if k < 0:
            continue
        own = segs[k].contacts
        nxt = segs[k + 1].contacts - own if k + 1 < len(segs) else frozenset()
        start = q[i].copy()
        for _ in range(PASSES):
            g_own, n_own = distance_rows(table, own, q[i])
            g_nxt, n_nxt = distance_rows(table, [c for c in nxt if active(table, c, q[i])], q[i])
            near = (g_nxt < distance_m * (1 - 1e-6)) & (g_nxt > -NEAR_M)
            g = np.concatenate([g_own, g_nxt[near]])
            n = np.vstack([n_own, n_nxt[near]])
            if not len(g) or np.all(np.abs(g - distance_m) < 1e-9):
                break
            a = (n * winv) @ n.T
            q[i] = q[i] + (winv[:, None] * n.T) @ np.linalg.pinv(a) @ (distance_m - g)
        d = q[i] - start
        if np.hypot(d[0], d[1]) + table.m_radius * abs(d[2]) > MAX_MOVE * distance_m:
            q[i] = start  # conflicting surfaces ask for a long step: keep the modeled sample
    return q
