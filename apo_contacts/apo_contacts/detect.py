"""Contact detection: the paper's conditions (1)-(3) as corrected, plus applicability.

For every pose, every feature pair of the moving part and the fixed parts is tested at once
in numpy (../shared/notes/cspace-math.md 1.6 and 2):

- ve: |signed distance of a convex moving vertex to a fixed edge line| < tol.ve, its foot
  within the edge (slack ``foot_slack``), and the applicability test: both moving edges
  leaving the vertex lie outside the fixed edge line (angular slack ``angle_slack``);
- ev: the same for a convex fixed vertex against a moving edge;
- vv: vertex distance < tol.vv and the two vertex cones do not overlap (angular slack);
- ee: 1 + n1.n2 < tol.ee_angle, |offset of the lines at the middle of their overlap| <
  tol.ee_offset, and an overlap longer than ``min_overlap``.

Seam features (formats.md) never make contacts. Detection is deliberately plain: with
tolerances set from tracker noise it lists false contacts, and selection sorts them out.
"""

import math
import weakref

import numpy as np

from apo_contacts.contacts import Contact, reduce_contacts
from apo_contacts.scene import DEFAULT_TOLERANCES, Tolerances

OVERLAP_MIN = 1e-9  # m; an ee overlap must be longer than this (a numerical zero) to count
CHUNK_ELEMENTS = 1 << 18  # pose chunk size so the (poses, features, features) arrays stay in cache

_CACHE = weakref.WeakKeyDictionary()


def default_angle_slack(tolerances):
    """Angular slack (rad) of the applicability test: the ee angle band, acos(1 - ee_angle)."""
    return math.acos(max(-1.0, 1.0 - tolerances.ee_angle))


def _cos_threshold(angle_slack):
    """n.R(theta)d >= this <=> the angle between n and R d is at most pi/2 + slack."""
    return math.cos(min(math.pi / 2 + max(angle_slack, 0.0), math.pi))


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _rot_coeffs(u, w):
    """(C, S) with R(theta)u . w = cos(theta) C + sin(theta) S, for u (A, 2), w (B, 2) -> (A, B)."""
    return u @ w.T, _cross(u[:, None, :], w[None, :, :])


class _Geometry:
    """Per-table constants of the detector (eligible features and their coefficients)."""

    def __init__(self, t):
        n = len(t.mv)
        self.n = n
        # Moving vertex: the unit vectors of the two body edges leaving it.
        self.m_out = t.m_dir
        self.m_in = -t.m_dir[(np.arange(n) - 1) % n]
        self.m_in_edge = (np.arange(n) - 1) % n
        # Fixed vertex: incoming and outgoing edge index, and the unit vectors leaving it.
        nf = len(t.fv)
        self.f_in_edge = np.empty(nf, dtype=int)
        self.f_out_edge = np.empty(nf, dtype=int)
        self.f_in_edge[t.f_end] = np.arange(len(t.f_end))
        self.f_out_edge[t.f_start] = np.arange(len(t.f_start))
        self.f_out = t.f_dir[self.f_out_edge]
        self.f_in = -t.f_dir[self.f_in_edge]

        # Line offsets n.P of every fixed edge (for the moving vertex / fixed line distances).
        self.f_np = np.sum(t.f_normal * t.fv[t.f_start], axis=1)
        # ve: convex moving vertices x non-seam fixed edges.
        self.ve_ok = t.m_convex[:, None] & ~t.fe_seam[None, :]
        self.fe = np.flatnonzero(~t.fe_seam)

        # ev: all moving edges x convex non-seam fixed vertices (moving-edge quantities in the body frame).
        self.ev_b = np.flatnonzero(t.fv_convex & ~t.fv_seam)
        a = t.mv[t.m_start]
        self.me_na = np.sum(t.m_normal * a, axis=1)
        self.me_da = np.sum(t.m_dir * a, axis=1)
        self.ev_out = _rot_coeffs(t.m_normal, self.f_out[self.ev_b])
        self.ev_in = _rot_coeffs(t.m_normal, self.f_in[self.ev_b])

        # ee: all moving edges x non-seam fixed edges; 1 + n1.n2 = 1 + c C + s S.
        self.ee = _rot_coeffs(t.m_normal, t.f_normal[self.fe])

        # Every possible contact once, as a flat object array; a hit (kind, i, j) is the code
        # offset[kind] + i * width[kind] + j, and rank[code] its position in sorted order.
        names = {
            "ve": (t.mv_names, t.fe_names),
            "ev": (t.me_names, t.fv_names),
            "vv": (t.mv_names, t.fv_names),
            "ee": (t.me_names, t.fe_names),
        }
        flat, self.offset, self.width = [], {}, {}
        for kind, (mov, fix) in names.items():
            self.offset[kind], self.width[kind] = len(flat), len(fix)
            flat.extend(Contact(kind, a, b) for a in mov for b in fix)
        self.flat = np.empty(len(flat), dtype=object)
        self.flat[:] = flat
        self.rank = np.empty(len(flat), dtype=np.int64)
        self.rank[sorted(range(len(flat)), key=flat.__getitem__)] = np.arange(len(flat))


def _geometry(table):
    g = _CACHE.get(table)
    if g is None:
        g = _CACHE[table] = _Geometry(table)
    return g


def _applicable(c, s, coeffs, idx, thr):
    """Applicability of hits: R(theta)u.w >= thr for the (C, S) coefficients at idx."""
    cc, ss = coeffs
    return c * cc[idx] + s * ss[idx] >= thr


def _nonzero(mask):
    """np.nonzero of an n-d mask, via flatnonzero (much faster for sparse 3-d masks)."""
    return np.unravel_index(np.flatnonzero(mask), mask.shape)


def _dot(a, b):
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]


def _line_distances(t, g, V):
    """Signed distances (N, n, K) of every moving vertex to every fixed edge line (> 0 outside)."""
    d = V @ t.f_normal.T
    d -= g.f_np
    return d


def _hits_ve(t, g, V, absD, c, s, tol, slack, thr):
    k, i, e = _nonzero(absD < tol.ve)
    keep = g.ve_ok[i, e]
    k, i, e = k[keep], i[keep], e[keep]
    p = _dot(V[k, i] - t.fv[t.f_start[e]], t.f_dir[e])
    ok = (p >= -slack) & (p <= t.f_len[e] + slack)
    k, i, e = k[ok], i[ok], e[ok]
    ck, sk = c[k], s[k]
    ok = _ve_app(t, g, ck, sk, i, e, thr)
    return k[ok], i[ok], e[ok]


def _hits_ev(t, g, poses, c, s, tol, slack, thr):
    b = t.fv[g.ev_b]
    rx = b[None, :, 0] - poses[:, 0:1]
    ry = b[None, :, 1] - poses[:, 1:2]
    bb = np.stack([c[:, None] * rx + s[:, None] * ry, -s[:, None] * rx + c[:, None] * ry], axis=2)  # body frame
    d = bb @ t.m_normal.T
    d -= g.me_na  # (N, Kb, E)
    k, jb, i = _nonzero(np.abs(d) < tol.ve)
    p = _dot(bb[k, jb], t.m_dir[i]) - g.me_da[i]
    ok = (p >= -slack) & (p <= t.m_len[i] + slack)
    k, jb, i = k[ok], jb[ok], i[ok]
    ck, sk = c[k], s[k]
    ok = _applicable(ck, sk, g.ev_out, (i, jb), thr) & _applicable(ck, sk, g.ev_in, (i, jb), thr)
    return k[ok], i[ok], g.ev_b[jb[ok]]


def _ve_app(t, g, c, s, vi, fe, thr):
    """ve applicability of moving vertices vi on fixed edges fe (full-table indices), per hit."""
    n = t.f_normal[fe]
    ok = np.ones(len(vi), dtype=bool)
    for u in (g.m_out[vi], g.m_in[vi]):
        ok &= c * _dot(u, n) + s * _cross(u, n) >= thr
    return ok


def _ev_app(t, g, c, s, me, fv, thr):
    """ev applicability of moving edges me on fixed vertices fv (full-table indices), per hit."""
    u = t.m_normal[me]
    ok = np.ones(len(me), dtype=bool)
    for w in (g.f_out[fv], g.f_in[fv]):
        ok &= c * _dot(u, w) + s * _cross(u, w) >= thr
    return ok


def _hits_vv(t, g, V, absD, c, s, tol, thr):
    # A vertex within tol.vv of a fixed vertex is within tol.vv of its outgoing edge's line:
    # candidates come from that band (each fixed vertex once, as its outgoing edge's start).
    k, i, e = _nonzero(absD < tol.vv)
    j = t.f_start[e]
    keep = ~t.fv_seam[j]
    k, i, j = k[keep], i[keep], j[keep]
    r = V[k, i] - t.fv[j]
    keep = _dot(r, r) < tol.vv * tol.vv
    k, i, j = k[keep], i[keep], j[keep]
    ck, sk = c[k], s[k]
    # The cones at the two vertices must not overlap. Convex-convex: some edge of one
    # separates the other's cone. Reflex vertex: the other cone fits in its (convex) outside.
    ve_in = _ve_app(t, g, ck, sk, i, g.f_in_edge[j], thr)
    ve_out = _ve_app(t, g, ck, sk, i, g.f_out_edge[j], thr)
    ev_in = _ev_app(t, g, ck, sk, g.m_in_edge[i], j, thr)
    ev_out = _ev_app(t, g, ck, sk, i, j, thr)
    mc, fc = t.m_convex[i], t.fv_convex[j]
    ok = np.where(
        mc & fc,
        ve_in | ve_out | ev_in | ev_out,
        np.where(mc, ve_in & ve_out, np.where(fc, ev_in & ev_out, False)),
    )
    return k[ok], i[ok], j[ok]


def _hits_ee(t, g, V, D, c, s, tol, min_overlap):
    cc, ss = g.ee
    a = np.multiply(c[:, None, None], cc)
    a += np.multiply(s[:, None, None], ss)
    k, i, jf = _nonzero(a < tol.ee_angle - 1.0)
    e = g.fe[jf]
    # The offset mid-overlap lies between the end vertices' line distances: prefilter on them.
    d0, d1 = D[k, t.m_start[i], e], D[k, t.m_end[i], e]
    keep = (np.minimum(d0, d1) < tol.ee_offset) & (np.maximum(d0, d1) > -tol.ee_offset)
    k, i, e, d0, d1 = k[keep], i[keep], e[keep], d0[keep], d1[keep]
    p = t.fv[t.f_start[e]]
    s0 = _dot(V[k, t.m_start[i]] - p, t.f_dir[e])
    s1 = _dot(V[k, t.m_end[i]] - p, t.f_dir[e])
    lo = np.maximum(0.0, np.minimum(s0, s1))
    hi = np.minimum(t.f_len[e], np.maximum(s0, s1))
    mid = 0.5 * (lo + hi)
    span = s1 - s0  # about -L_m for anti-parallel edges, never 0
    offset = d0 + (d1 - d0) * (mid - s0) / span
    ok = (hi - lo > min_overlap) & (np.abs(offset) < tol.ee_offset)
    return k[ok], i[ok], e[ok]


def _detect(table, poses, tolerances, foot_slack, angle_slack, min_overlap):
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    if q.ndim != 2 or q.shape[1] != 3:
        raise ValueError(f"poses must be (N, 3), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("poses must be finite (no NaN or inf)")
    tol = tolerances if tolerances is not None else table.scene.tolerances
    if isinstance(tol, dict):
        tol = Tolerances(**{k: float(v) for k, v in tol.items() if k in DEFAULT_TOLERANCES})
    if foot_slack is None:
        foot_slack = tol.ve
    if angle_slack is None:
        angle_slack = default_angle_slack(tol)
    thr = _cos_threshold(angle_slack)
    g = _geometry(table)
    poses_of, codes = [], []
    width = max(1, len(table.mv) * len(table.fv))
    step = max(1, CHUNK_ELEMENTS // width)
    for start in range(0, len(q), step):
        qc = q[start : start + step]
        c, s = np.cos(qc[:, 2]), np.sin(qc[:, 2])
        V = table.world_moving_vertices(qc)
        D = _line_distances(table, g, V)
        absD = np.abs(D)
        found = (
            ("ve", _hits_ve(table, g, V, absD, c, s, tol, foot_slack, thr)),
            ("ev", _hits_ev(table, g, qc, c, s, tol, foot_slack, thr)),
            ("vv", _hits_vv(table, g, V, absD, c, s, tol, thr)),
            ("ee", _hits_ee(table, g, V, D, c, s, tol, min_overlap)),
        )
        for kind, (k, i, j) in found:
            poses_of.append(k + start)
            codes.append(g.offset[kind] + i * g.width[kind] + j)
    if not codes:
        return []
    k = np.concatenate(poses_of)
    code = np.concatenate(codes)
    order = np.argsort(k * len(g.flat) + g.rank[code], kind="stable")
    contacts = g.flat[code[order]].tolist()
    bounds = np.searchsorted(k[order], np.arange(len(q) + 1)).tolist()
    return [contacts[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def detect_pairs(table, poses, tolerances=None, *, foot_slack=None, angle_slack=None, min_overlap=OVERLAP_MIN):
    """Raw (unreduced) contact pairs at each pose.

    Parameters
    ----------
    table : FeatureTable
    poses : (N, 3) ndarray, (x [m], y [m], theta [rad]) of the moving part
    tolerances : Tolerances or dict of its fields, optional (default: the scene's)
    foot_slack : float, m, how far a ve/ev foot may fall outside its edge (default tol.ve)
    angle_slack : float, rad, slack of the applicability test (default acos(1 - tol.ee_angle))
    min_overlap : float, m, shortest ee overlap that counts

    Returns
    -------
    list of N sorted lists of Contact
    """
    return _detect(table, poses, tolerances, foot_slack, angle_slack, min_overlap)


def detect_contacts(table, poses, tolerances=None, **kwargs):
    """Reduced contact sets (formats.md) of the detected pairs: list of N frozensets."""
    return _reduce_all(table, detect_pairs(table, poses, tolerances, **kwargs))


def _reduce_all(table, pairs):
    """reduce_contacts of each list, once per distinct list (neighbouring poses repeat them)."""
    memo = {}
    out = []
    for p in pairs:
        key = tuple(p)
        r = memo.get(key)
        if r is None:
            r = memo[key] = reduce_contacts(p, table)
        out.append(r)
    return out


class _Exact:
    """Tolerances-like thresholds for ground truth: distances below eps, angle residual below eps."""

    def __init__(self, eps):
        self.ve = self.vv = self.ee_offset = eps
        self.ee_angle = 1.0 - math.cos(eps)


def true_contacts(table, poses, eps=1e-7):
    """Exact reduced contact sets of noise-free poses: list of N frozensets.

    Distances below ``eps`` (m), applicability and ee angle within ``eps`` (rad), feet within
    ``eps`` of their edges and ee overlaps longer than ``eps``.
    """
    return _reduce_all(table, _detect(table, poses, _Exact(eps), eps, eps, eps))
