"""Ground-truth checks of generated paths: no penetration, declared contacts hold and are
exactly the geometric contacts at interior poses.

Uses ``apo_contacts.detect.true_contacts`` / ``apo_contacts.collision.penetration_depth``
when they exist; otherwise the small exact versions here (shapely + numpy).
"""

import numpy as np
import shapely

from apo_contacts.contacts import Contact, reduce_contacts
from apo_contacts.contacts import format_contact_set as fmt
from apo_contacts.errors import InputError
from apo_cspace.constraints import stack_constraints

PENETRATION_TOL = 1e-9  # m
HOLD_TOL = 1e-9  # m, residual of declared contacts
CONTACT_EPS = 1e-7  # m, a feature pair this close is in contact (exact poses)
END_MARGIN = 1e-5  # m, poses this close to a leg's ends are not compared (residuals still are)
JUMP_TOL = 1e-7  # m, a step left after bisection larger than this is a discontinuity
CHECKS_PER_LEG = 41  # interior samples per leg besides the frames

try:  # the contact engine's versions, once they are in the tree
    from apo_contacts.detect import true_contacts as _engine_true_contacts
except ImportError:  # pragma: no cover - depends on the tree's state
    _engine_true_contacts = None
try:
    from apo_contacts.collision import penetration_depth as _engine_penetration
except ImportError:  # pragma: no cover
    _engine_penetration = None


def exact_contacts(table, poses, eps=CONTACT_EPS):
    """Reduced contact sets (list of frozenset) of noise-free poses (N, 3), eps in metres."""
    if _engine_true_contacts is not None:
        return [frozenset(s) for s in _engine_true_contacts(table, poses, eps)]
    return local_exact_contacts(table, poses, eps)


def local_exact_contacts(table, poses, eps=CONTACT_EPS):
    """Exact contacts by direct geometry: distances below eps, feet within the features, and
    applicability (the edges next to the touching vertex stay outside the other feature)."""
    q = np.atleast_2d(poses)
    wv = table.world_moving_vertices(q)  # (N, n, 2)
    c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
    wdir = np.stack(
        [
            c * table.m_dir[None, :, 0] - s * table.m_dir[None, :, 1],
            s * table.m_dir[None, :, 0] + c * table.m_dir[None, :, 1],
        ],
        axis=2,
    )  # (N, n, 2)
    fe_ok = ~table.fe_seam
    fv_ok = ~table.fv_seam
    p0 = table.fv[table.f_start]
    # unit vectors along the two edges leaving each vertex: moving (N, n, 2, 2) world, fixed (M, 2, 2)
    prev = np.roll(np.arange(len(table.mv)), 1)
    body_out = np.stack([table.m_dir, -table.m_dir[prev]], axis=1)
    out_dirs = np.stack(
        [
            c[:, :, None] * body_out[None, :, :, 0] - s[:, :, None] * body_out[None, :, :, 1],
            s[:, :, None] * body_out[None, :, :, 0] + c[:, :, None] * body_out[None, :, :, 1],
        ],
        axis=3,
    )
    incoming = np.array([np.flatnonzero(table.f_end == j)[0] for j in range(len(table.fv))])
    outgoing = np.array([np.flatnonzero(table.f_start == j)[0] for j in range(len(table.fv))])
    fixed_out = np.stack([table.f_dir[outgoing], -table.f_dir[incoming]], axis=1)
    out = []
    for k in range(len(q)):
        found = set()
        rel = wv[k][:, None, :] - p0[None, :, :]  # (n, E, 2)
        dist = np.einsum("nej,ej->ne", rel, table.f_normal)
        foot = np.einsum("nej,ej->ne", rel, table.f_dir)
        hit = (np.abs(dist) < eps) & (foot > -eps) & (foot < table.f_len[None, :] + eps) & fe_ok[None, :]
        hit &= _ve_applicable(out_dirs[k], table.f_normal, eps)
        found |= {Contact("ve", table.mv_names[i], table.fe_names[j]) for i, j in zip(*np.nonzero(hit), strict=True)}
        nrm = np.stack([wdir[k][:, 1], -wdir[k][:, 0]], axis=1)  # (n, 2) outward normals of moving edges
        rel = table.fv[None, :, :] - wv[k][table.m_start][:, None, :]  # (n, M, 2)
        dist = np.einsum("nmj,nj->nm", rel, nrm)
        foot = np.einsum("nmj,nj->nm", rel, wdir[k])
        hit = (np.abs(dist) < eps) & (foot > -eps) & (foot < table.m_len[:, None] + eps) & fv_ok[None, :]
        hit &= np.all(np.einsum("nj,mkj->nmk", nrm, fixed_out) >= -eps, axis=2)  # fixed edges outside
        found |= {Contact("ev", table.me_names[i], table.fv_names[j]) for i, j in zip(*np.nonzero(hit), strict=True)}
        d = np.linalg.norm(wv[k][:, None, :] - table.fv[None, :, :], axis=2)
        found |= {
            Contact("vv", table.mv_names[i], table.fv_names[j])
            for i, j in zip(*np.nonzero((d < eps) & fv_ok[None, :]), strict=True)
        }
        anti = (1.0 + nrm @ table.f_normal.T) < 1e-8  # anti-parallel; flushness tested below
        for i, j in zip(*np.nonzero(anti & fe_ok[None, :]), strict=True):
            a, b = wv[k][table.m_start[i]], wv[k][table.m_end[i]]
            da, db = (a - p0[j]) @ table.f_normal[j], (b - p0[j]) @ table.f_normal[j]
            pa = (a - p0[j]) @ table.f_dir[j]
            if abs(da) < eps and abs(db) < eps and eps < pa < table.f_len[j] + table.m_len[i] - eps:
                found.add(Contact("ee", table.me_names[i], table.fe_names[j]))
        out.append(reduce_contacts(found, table))
    return out


def _ve_applicable(dirs, normals, eps):
    """(n, E) bool: both edges leaving each moving vertex stay outside each fixed edge's line."""
    return np.all(np.einsum("nkj,ej->nek", dirs, normals) >= -eps, axis=2)


def penetration(table, poses):
    """Penetration depth (N,) in metres of the moving part into the fixed parts (0 if none)."""
    if _engine_penetration is not None:
        return np.asarray(_engine_penetration(table, poses), dtype=float)
    return local_penetration(table, poses)


def local_penetration(table, poses):
    """Depth of the deepest vertex of either polygon inside the other; overlap area counts too."""
    q = np.atleast_2d(poses)
    fixed = [shapely.Polygon(b.polygon) for b in table.scene.fixed]
    fixed_rings = [p.exterior for p in fixed]
    fverts = shapely.points(table.fv)
    perim = float(np.sum(table.m_len))
    out = np.zeros(len(q))
    for k, wv in enumerate(table.world_moving_vertices(q)):
        moving = shapely.Polygon(wv)
        pts = shapely.points(wv)
        depth = 0.0
        for poly, ring in zip(fixed, fixed_rings, strict=True):
            inside = shapely.contains_properly(poly, pts)
            if inside.any():
                depth = max(depth, float(np.max(shapely.distance(ring, pts[inside]))))
            area = shapely.intersection(poly, moving).area
            depth = max(depth, area / perim)  # a sliver of depth d along the whole boundary
        inside = shapely.contains_properly(moving, fverts)
        if inside.any():
            depth = max(depth, float(np.max(shapely.distance(moving.exterior, fverts[inside]))))
        out[k] = depth
    return out


def path_jump(path, rho, grid=200, levels=40, suspects=3):
    """Largest step (m, weighted metric) left after bisecting the biggest grid steps ``levels``
    times: ~0 for a continuous path, the jump size where the projection switches branch."""
    lam = np.linspace(0.0, path.lam_end, grid + 1)
    q = path.pose(lam)
    steps = _dist(np.diff(q, axis=0), np.zeros(3), rho)
    worst = 0.0
    for i in np.argsort(steps)[::-1][:suspects]:
        a, b, qa, qb = lam[i], lam[i + 1], q[i], q[i + 1]
        for _ in range(levels):
            m = 0.5 * (a + b)
            qm = path.pose(m)[0]
            if _dist(qm[None], qa, rho)[0] >= _dist(qm[None], qb, rho)[0]:
                b, qb = m, qm
            else:
                a, qa = m, qm
        worst = max(worst, float(_dist(qa[None], qb, rho)[0]))
    return worst


def validate(table, motion, paths, starts, t, poses, leg_of):
    """Raise InputError (motion file, leg) unless every leg is a clean compliant motion."""
    for k, p in enumerate(paths):
        where = f"legs[{k}] ({p.leg.name})"
        jump = path_jump(p, table.m_radius)
        if jump > JUMP_TOL:
            raise InputError(
                motion.source,
                where,
                f"the path jumps by {jump:.3g} m (the part cannot follow the commanded pose continuously)",
            )
        lam = np.linspace(0.0, p.lam_end, CHECKS_PER_LEG + 2)
        q = np.vstack([p.pose(lam), poses[leg_of == k]])
        depth = penetration(table, q)
        if np.max(depth) > PENETRATION_TOL:
            i = int(np.argmax(depth))
            raise InputError(
                motion.source,
                where,
                f"the part penetrates a fixed part by {depth[i]:.3g} m at {np.round(q[i], 6).tolist()}",
            )
        if p.leg.contacts:
            g, _ = stack_constraints(table, p.leg.contacts, q)
            if np.max(np.abs(g)) > HOLD_TOL:
                raise InputError(motion.source, where, f"declared contacts lost (residual {np.max(np.abs(g)):.3g} m)")
        rho = table.m_radius
        near = np.minimum(_dist(q, p.start, rho), _dist(q, p.end, rho)) < END_MARGIN
        found = exact_contacts(table, q[~near])  # near the ends the next contacts may already touch
        for i, f in zip(np.flatnonzero(~near), found, strict=True):
            if f != p.leg.contacts:
                raise InputError(
                    motion.source,
                    where,
                    f"true contacts {fmt(f)} differ from the declared {fmt(p.leg.contacts)} at {np.round(q[i], 6).tolist()}",
                )
        if k + 1 < len(paths) and np.max(np.abs(paths[k + 1].start - p.end)) > 1e-12:
            raise InputError(motion.source, where, "leg end and next start differ")


def _dist(q, ref, rho):
    d = q - ref[None, :]
    return np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (rho * d[:, 2]) ** 2)
