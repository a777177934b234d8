"""Quasi-static compliant contact: the part at the non-penetrating pose nearest the hand's.

The hand holds the part through a stiff spring; without friction or inertia the part sits,
at every instant, at the configuration nearest the commanded one (metric dx^2 + dy^2 +
(rho dtheta)^2, rho the part's largest vertex radius) among those that do not penetrate a
fixed part, found by continuation from the previous instant so the part slides along
surfaces instead of jumping through them. The commanded pose may lie inside a surface: the
part then presses on it.

Geometry is exact polygon geometry only: signed distances of every moving vertex to every
boundary segment of the fixed parts' union, and of every convex fixed vertex to every moving
edge (in the part's frame), with their gradients in (x, y, theta). Each instant solves
min |z - z_cmd|^2 subject to the linearised distances being >= 0 (z = (x, y, rho theta)),
re-linearised at each iterate (sequential projection) until the distances are met to
rounding. Nothing here knows contact kinds or c-space features: contacts are read off the
resulting poses afterwards, at 1e-7 m (``apo_contacts.detect.true_contacts``).
"""

import itertools

import numpy as np
import shapely
from shapely.geometry.polygon import orient

MAX_STEP = 2e-4  # m in z: the largest move of one iterate (the linearisation's trust region)
NEAR = 1e-3  # m: pairs closer than this (plus the step) are constraints of an instant
DEEP = 5e-4  # m: a pair this far behind its segment's line is another side of a part (> a step's reach)
EXTEND = 2e-3  # m: line distances hold this far past a segment's end at an inner corner
FEAS_TOL = 1e-12  # m: a constraint counts as met within this
DONE_STEP = 3e-7  # m: an instant is solved when its last move was this small
ITERATIONS = 60  # iterates per instant at most (a 1 mm press converges in 3-6)
HALVINGS = 12  # a move is halved at most this often (to 1/4096) before the instant gives up
CURVATURE = 100.0  # 1/m: second-order error of a move s is below CURVATURE * s^2 (1 / (part size))


def _rings(scene):
    """Boundary rings of the fixed parts' union, interior on the left (seams are gone)."""
    union = shapely.union_all([shapely.Polygon(b.polygon) for b in scene.fixed])
    rings = []
    for poly in shapely.get_parts(union):
        poly = orient(poly, 1.0)
        for ring in (poly.exterior, *poly.interiors):
            pts = np.asarray(ring.coords)[:-1]
            rings.append(pts)
    return rings


def _edges_of(pts):
    """Segments of a ring: start a, unit direction u, outward normal n, and the range [lo, hi]
    of the foot (along u from a) where the line distance holds: the segment, extended by
    EXTEND past an end at a reflex or straight vertex (past an inner corner the solid goes
    on behind the line; only at a convex corner does the distance turn round the end)."""
    a = pts
    b = np.roll(pts, -1, axis=0)
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / length[:, None]
    n = np.column_stack([u[:, 1], -u[:, 0]])  # outward: interior is on the left
    convex = _convex(pts)
    lo = np.where(convex, 0.0, -EXTEND)
    hi = length + np.where(np.roll(convex, -1), 0.0, EXTEND)
    return a, u, n, lo, hi


def _convex(pts):
    e = np.roll(pts, -1, axis=0) - pts
    ein = np.roll(e, 1, axis=0)
    return ein[:, 0] * e[:, 1] - ein[:, 1] * e[:, 0] > 0


def _segment_distance(px, py, seg):
    """Distance of points (P,) to segments (S,) seen from outside, and its gradient.

    Returns d, gx, gy (P, S): the signed line distance with the normal as gradient where the
    foot lies in the segment's range [lo, hi], else the distance to the nearer end point with the unit vector
    from it (never negative: a penetration shows on a neighbouring segment's line).
    """
    ax, ay, ux, uy, nx, ny, lo, hi = seg
    rx = px[:, None] - ax
    ry = py[:, None] - ay
    s = rx * ux + ry * uy
    inside = (s >= lo) & (s <= hi)
    end = np.minimum(np.maximum(s, lo), hi)
    ex = rx - end * ux
    ey = ry - end * uy
    dist = np.sqrt(ex * ex + ey * ey)
    use_n = inside | (dist <= 1e-12)
    inv = 1.0 / np.maximum(dist, 1e-300)
    d = np.where(inside, rx * nx + ry * ny, dist)
    return d, np.where(use_n, nx, ex * inv), np.where(use_n, ny, ey * inv)


def _seg_arrays(a, u, n, lo, hi):
    return (a[:, 0], a[:, 1], u[:, 0], u[:, 1], n[:, 0], n[:, 1], lo, hi)


class ContactSim:
    """A scene's exact geometry and the quasi-static solver of the part's pose."""

    def __init__(self, scene):
        self.scene = scene
        self.body = np.asarray(scene.moving.polygon, dtype=float)
        self.rho = float(np.max(np.hypot(self.body[:, 0], self.body[:, 1])))
        self.m_edges = _seg_arrays(*_edges_of(self.body))
        rings = _rings(scene)
        self.f_edges = _seg_arrays(*(np.concatenate(parts) for parts in zip(*(_edges_of(r) for r in rings), strict=True)))
        self.f_pts = np.concatenate([r[_convex(r)] for r in rings])  # convex fixed vertices
        self.m_pts = self.body[_convex(self.body)]  # convex moving vertices (body frame)
        self.fixed = shapely.union_all([shapely.Polygon(b.polygon) for b in scene.fixed])
        shapely.prepare(self.fixed)
        self.w = np.array([1.0, 1.0, self.rho])
        self._last = None  # (pose, z, d, G) where the latest instant ended

    # --- geometry -------------------------------------------------------------------------

    def world_vertices(self, q):
        q = np.atleast_2d(q)
        c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
        x, y = self.body[:, 0], self.body[:, 1]
        return np.stack([c * x - s * y + q[:, 0:1], s * x + c * y + q[:, 1:2]], axis=-1)

    def pair_distances(self, q, near=None):
        """Distances (K,) of the vertex-segment pairs at one pose and their gradients (K, 3) in
        z; with ``near = (lo, hi)`` only the pairs with lo < d < hi."""
        c, s = np.cos(q[2]), np.sin(q[2])
        bx, by = self.m_pts[:, 0], self.m_pts[:, 1]
        rx, ry = c * bx - s * by, s * bx + c * by  # R p
        d1, gx1, gy1 = _segment_distance(rx + q[0], ry + q[1], self.f_edges)
        th1 = gy1 * rx[:, None] - gx1 * ry[:, None]  # g . (J R p)
        wx, wy = self.f_pts[:, 0] - q[0], self.f_pts[:, 1] - q[1]
        px, py = c * wx + s * wy, -s * wx + c * wy  # R^T (w - t)
        d2, bx2, by2 = _segment_distance(px, py, self.m_edges)
        gx2, gy2 = -(c * bx2 - s * by2), -(s * bx2 + c * by2)  # -R g_b
        th2 = bx2 * py[:, None] - by2 * px[:, None]  # -g_b . (J p)
        d = np.concatenate([d1.ravel(), d2.ravel()])
        G = np.empty((len(d), 3))
        G[:, 0] = np.concatenate([gx1.ravel(), gx2.ravel()])
        G[:, 1] = np.concatenate([gy1.ravel(), gy2.ravel()])
        G[:, 2] = np.concatenate([th1.ravel(), th2.ravel()]) / self.rho  # gradient in z = (x, y, rho theta)
        if near is not None:
            keep = (d > near[0]) & (d < near[1])
            d, G = d[keep], G[keep]
        return d, G

    def clearance(self, poses):
        """Distance (N,) of the part at poses to the fixed parts (0 when touching or inside)."""
        return shapely.distance(self.fixed, shapely.polygons(self.world_vertices(poses)))

    # --- the solver --------------------------------------------------------------------------

    def settle(self, q_prev, q_cmd):
        """The non-penetrating pose nearest q_cmd reached continuously from q_prev (feasible).

        Each iterate projects q_cmd onto the distances linearised at the current pose and moves
        at most MAX_STEP towards it, halving the move while it penetrates by more than its
        second-order error (a first-order miss: a kink such as corner on corner); it stops
        when the last move was below DONE_STEP. Should it not converge, the last iterate that
        penetrates nothing is kept (the part snags there for this instant)."""
        last = self._last
        if last is not None and np.array_equal(last[0], q_prev):
            z, d, G = last[1:]  # the previous instant ended here: same linearisation
        else:
            z = np.asarray(q_prev, float) * self.w
            d, G = self._near(z)
        zc = np.asarray(q_cmd, float) * self.w
        safe = (z, d, G)
        for _ in range(ITERATIONS):
            step = project(zc, G, G @ z - d) - z
            size = float(np.sqrt(step @ step))
            if size > MAX_STEP:
                step *= MAX_STEP / size
            for _ in range(HALVINGS):
                z_new = z + step
                d_new, G_new = self._near(z_new)
                moved = float(np.sqrt(step @ step))
                if not len(d_new) or d_new.min() >= -FEAS_TOL - CURVATURE * moved * moved:
                    break
                step *= 0.5
            else:
                break  # snagged: no move along the linearisation stays out
            z, d, G = z_new, d_new, G_new
            if not len(d) or d.min() >= -FEAS_TOL:
                safe = (z, d, G)
                if size <= DONE_STEP:
                    break
        z, d, G = safe
        q = z / self.w
        self._last = (q, z, d, G)
        return q

    def _near(self, z):
        return self.pair_distances(z / self.w, (-DEEP, NEAR + 2 * MAX_STEP))

    def follow(self, commanded):
        """Poses (N, 3) of the part along commanded poses (N, 3), from the first (free) one."""
        commanded = np.asarray(commanded, float)
        out = np.empty_like(commanded)
        free = self.clearance(commanded) > 1e-9
        if not free[0]:
            raise ValueError("the commanded trajectory must start clear of the fixed parts")
        out[0] = commanded[0]
        following = True
        for k in range(1, len(commanded)):
            if following and free[k]:
                out[k] = commanded[k]
                continue
            out[k] = self.settle(out[k - 1], commanded[k])
            following = bool(np.all(np.abs((out[k] - commanded[k]) * self.w) < 1e-12))
        return out


_COMBOS = {}


def _combos(r, size):
    key = (r, size)
    hit = _COMBOS.get(key)
    if hit is None:
        hit = _COMBOS[key] = np.array(list(itertools.combinations(range(r), size)), dtype=int).reshape(-1, size)
    return hit


def project(zc, G, h, tol=FEAS_TOL):
    """Euclidean projection of zc (3,) onto {z : G z >= h} (G (K, 3)): the first feasible KKT
    point over active sets of 1, 2 then 3 rows (vectorised over the sets), dual coordinate
    ascent when degenerate. The problem is convex, so any KKT point is the projection."""
    if len(h) == 0:
        return zc.copy()
    b = h - G @ zc  # the step s = z - zc must satisfy G s >= b
    if b.max() <= tol:
        return zc.copy()
    gg = G @ G.T
    gn = np.diag(gg)
    # one active row
    lam = np.maximum(b, 0.0) / gn
    ok = b > tol
    F = gg * lam[None, :]  # column i: G s_i with s_i = lam_i G_i
    good = ok & np.all(F >= b[:, None] - tol, axis=0)
    if good.any():
        i = np.flatnonzero(good)[0]
        return zc + lam[i] * G[i]
    # two active rows, closed form
    S = _combos(len(b), 2)
    i, j = S[:, 0], S[:, 1]
    a11, a12, a22 = gn[i], gg[i, j], gn[j]
    det = a11 * a22 - a12 * a12
    fine = det > 1e-20 * a11 * a22
    i, j, a11, a12, a22, det = i[fine], j[fine], a11[fine], a12[fine], a22[fine], det[fine]
    l1 = (a22 * b[i] - a12 * b[j]) / det
    l2 = (a11 * b[j] - a12 * b[i]) / det
    keep = (l1 >= 0.0) & (l2 >= 0.0)
    if keep.any():
        i, j, l1, l2 = i[keep], j[keep], l1[keep], l2[keep]
        F = gg[:, i] * l1 + gg[:, j] * l2
        good = np.all(F >= b[:, None] - tol, axis=0)
        if good.any():
            k = np.flatnonzero(good)[0]
            return zc + l1[k] * G[i[k]] + l2[k] * G[j[k]]
    # three active rows
    S = _combos(len(b), 3)
    if len(S):
        M = gg[S[:, :, None], S[:, None, :]]
        det = np.linalg.det(M)
        fine = np.abs(det) > 1e-18
        if fine.any():
            S = S[fine]
            lam3 = np.linalg.solve(M[fine], b[S][..., None])[..., 0]
            keep = np.all(lam3 >= 0.0, axis=1)
            if keep.any():
                S, lam3 = S[keep], lam3[keep]
                F = np.einsum("kcs,cs->kc", gg[:, S], lam3)
                good = np.all(F >= b[:, None] - tol, axis=0)
                if good.any():
                    k = np.flatnonzero(good)[0]
                    return zc + lam3[k] @ G[S[k]]
    return _dual_ascent(zc, G, h)


def _dual_ascent(zc, G, h, sweeps=500):
    """Projection by coordinate ascent on the dual (Hildreth's method): slow but always defined."""
    lam = np.zeros(len(h))
    z = zc.copy()
    gn = np.maximum(np.sum(G * G, axis=1), 1e-300)
    for _ in range(sweeps):
        for k in range(len(h)):
            delta = max(-lam[k], (h[k] - G[k] @ z) / gn[k])
            lam[k] += delta
            z += delta * G[k]
    return z
