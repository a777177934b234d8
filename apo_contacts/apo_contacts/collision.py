"""Collision and penetration depth of the moving part against the fixed parts, vectorized.

The depth of a pose is the deepest vertex of one part inside the other: moving vertices
inside the union of the fixed parts (distance to the union's boundary, so seams between
touching fixed parts are not surfaces) and fixed vertices inside the moving polygon
(distance to its boundary, computed in the body frame). For small penetrations this is the
distance the part must move back. Crossings with no vertex inside (a thin part straight
through another) fall back on shapely: the width of the overlap region (short side of its
minimum rotated rectangle), computed only where the interiors meet. Touching poses give 0.
Poses a separating-axis test in numpy shows to overlap by far less than any crossing that
counts (touching, the common case) skip shapely.
"""

import weakref

import numpy as np
import shapely

from apo_contacts.polygons import ccw, convex_pieces, is_convex

COLLISION_TOL = 1e-6  # m; formats.md: no penetration beyond numerical noise
AREA_EPS = 1e-14  # m^2; overlap areas below this are touching, not crossing
# Poses whose overlap with the fixed parts is provably below this area (separating axes, in
# numpy) skip GEOS: their crossing depth is 0. Far below AREA_EPS, far above rounding (~1e-18).
SEPARATED_AREA = 0.1 * AREA_EPS

_CACHE = weakref.WeakKeyDictionary()


class _Shapes:
    """Per-table prepared geometry: fixed union, its boundary segments, the moving polygon."""

    def __init__(self, table):
        fixed = shapely.union_all([shapely.Polygon(b.polygon) for b in table.scene.fixed])
        self.fixed = fixed
        shapely.prepare(fixed)
        rings = [r for p in shapely.get_parts(fixed) for r in (p.exterior, *p.interiors)]
        self.f_a, self.f_b = _segments(rings)
        # Fixed vertices on the union's boundary (seam vertices inside the union are redundant).
        self.f_pts = np.unique(np.concatenate([np.asarray(r.coords)[:-1] for r in rings]), axis=0)
        moving = shapely.Polygon(table.mv)
        self.moving = moving
        shapely.prepare(moving)
        self.m_a, self.m_b = _segments([moving.exterior])
        self.m_radius_sq = table.m_radius**2 * (1 + 1e-9)  # the part lies in this disk
        self.sat = _separation_setup(table.mv, [b.polygon for b in table.scene.fixed])


def _segments(rings):
    a = np.concatenate([np.asarray(r.coords)[:-1] for r in rings])
    b = np.concatenate([np.asarray(r.coords)[1:] for r in rings])
    return a, b


def _shapes(table):
    s = _CACHE.get(table)
    if s is None:
        s = _CACHE[table] = _Shapes(table)
    return s


def _outward(ring):
    """Unit outward normals (n, 2) of a ccw ring's edges and the support value of each (n,)."""
    e = np.roll(ring, -1, axis=0) - ring
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
    return n, np.sum(n * ring, axis=1)


def _separation_setup(moving, fixed_polygons):
    """Constant data of _separated, or None when the moving polygon is not convex.

    The fixed polygons are split into convex pieces (polygons.convex_pieces), padded to equal
    vertex and edge counts by repeating their first vertex / edge.
    """
    m = ccw(moving)
    if not is_convex(m):
        return None
    pieces = []
    for poly in fixed_polygons:
        try:
            pieces += convex_pieces(poly)
        except ValueError:  # no ear found (collinear runs): leave every pose to GEOS
            return None
    size = max(len(p) for p in pieces)
    verts = np.array([np.r_[p, np.repeat(p[:1], size - len(p), axis=0)] for p in pieces])  # (P, V, 2)
    normals, support = zip(*(_outward(p) for p in pieces), strict=True)
    f_n = np.array([np.r_[n, np.repeat(n[:1], size - len(n), axis=0)] for n in normals])  # (P, V, 2)
    f_h = np.array([np.r_[h, np.repeat(h[:1], size - len(h))] for h in support])  # (P, V)
    m_n, m_h = _outward(m)
    box = np.stack([verts.min(axis=1), verts.max(axis=1)], axis=1)  # (P, 2 lo/hi, 2 xy)
    diameter = max(np.hypot(*(a - b)) for a in m for b in m)
    # A piece and the moving part separated up to ``tol`` along some axis overlap in a slab of
    # that width inside the moving part: area <= tol * diameter, summed over the pieces.
    tol = SEPARATED_AREA / (len(pieces) * diameter)
    return m_n, m_h, verts, f_n, f_h, box, tol


def _separated(sat, q, world):
    """True (N,) where the moving part at poses q (N, 3) (world vertices (N, n, 2)) overlaps the
    fixed parts by less than SEPARATED_AREA: every convex piece has a separating axis among
    the coordinate axes, its own edge normals or the moving part's (a touching pair has one,
    with gap 0)."""
    m_n, m_h, verts, f_n, f_h, box, tol = sat
    lo, hi = world.min(axis=1)[:, None, :], world.max(axis=1)[:, None, :]  # (N, 1, 2) against boxes (P, 2)
    near = ~np.any((lo >= box[:, 1] - tol) | (hi <= box[:, 0] + tol), axis=2)  # (N, P)
    k, p = np.nonzero(near)
    if not len(k):
        return np.ones(len(q), dtype=bool)
    c, s = np.cos(q[k, 2])[:, None], np.sin(q[k, 2])[:, None]
    ax, ay = c * m_n[:, 0] - s * m_n[:, 1], s * m_n[:, 0] + c * m_n[:, 1]  # moving axes in the world (K, A)
    v = verts[p]  # (K, V, 2)
    low = np.min(ax[:, :, None] * v[:, None, :, 0] + ay[:, :, None] * v[:, None, :, 1], axis=2)
    apart = np.any(low >= m_h - tol + ax * q[k, 0:1] + ay * q[k, 1:2], axis=1)
    n = f_n[p]  # (K, V, 2): the piece's axes
    low = np.min(world[k, :, None, 0] * n[:, None, :, 0] + world[k, :, None, 1] * n[:, None, :, 1], axis=1)
    apart |= np.any(low >= f_h[p] - tol, axis=1)
    out = np.ones(len(q), dtype=bool)
    out[k[~apart]] = False
    return out


def _distance_to_segments(p, a, b):
    """Distance (K,) of points p (K, 2) to the nearest of segments a -> b (E, 2)."""
    if len(p) == 0:
        return np.zeros(0)
    d = b - a
    dd = np.maximum(np.sum(d * d, axis=1), 1e-300)
    rx = p[:, None, 0] - a[None, :, 0]
    ry = p[:, None, 1] - a[None, :, 1]
    t = np.clip((rx * d[:, 0] + ry * d[:, 1]) / dd, 0.0, 1.0)
    ex = rx - t * d[:, 0]
    ey = ry - t * d[:, 1]
    return np.sqrt(np.min(ex * ex + ey * ey, axis=1))


def _vertex_depth(shapes, world, body):
    """Deepest vertex of one part inside the other: world (N, n, 2) moving, body (N, m, 2) fixed."""
    n = len(world)
    depth = np.zeros(n)
    inside = shapely.contains_xy(shapes.fixed, world[..., 0], world[..., 1])
    k, i = np.nonzero(inside)
    np.maximum.at(depth, k, _distance_to_segments(world[k, i], shapes.f_a, shapes.f_b))
    # the moving polygon lies in the disk of its largest vertex radius: only fixed vertices in
    # that disk can be inside it (most of a large scene's are far from the part)
    k, j = np.nonzero(body[..., 0] ** 2 + body[..., 1] ** 2 <= shapes.m_radius_sq)
    inside = shapely.contains_xy(shapes.moving, body[k, j, 0], body[k, j, 1])
    k, j = k[inside], j[inside]
    np.maximum.at(depth, k, _distance_to_segments(body[k, j], shapes.m_a, shapes.m_b))
    return depth


def _crossing_depth(shapes, world):
    """Overlap width (K,) of moving polygons at world vertices (K, n, 2) with the fixed union."""
    out = np.zeros(len(world))
    polys = shapely.polygons(world)
    hit = np.flatnonzero(shapely.intersects(shapes.fixed, polys))
    # Touching (boundaries meet, interiors do not) is the common case: poses projected onto a
    # contact feature lie on the fixed surface. GEOS decides it with exact predicates, without
    # building the overlay; a touching pair's intersection has no area, so its width is 0.
    hit = hit[~shapely.touches(shapes.fixed, polys[hit])]
    if len(hit) == 0:
        return out
    inter = shapely.intersection(polys[hit], shapes.fixed)
    parts, owner = shapely.get_parts(inter, return_index=True)
    area = shapely.area(parts)
    big = area > AREA_EPS
    parts, owner = parts[big], owner[big]
    if len(parts) == 0:
        return out
    rect = shapely.minimum_rotated_rectangle(parts)
    width = np.zeros(len(parts))
    ok = shapely.get_num_coordinates(rect) == 5  # a proper rectangle (else degenerate: width 0)
    if np.any(ok):
        c = shapely.get_coordinates(rect[ok]).reshape(-1, 5, 2)
        sides = np.hypot(c[:, 1:3, 0] - c[:, 0:2, 0], c[:, 1:3, 1] - c[:, 0:2, 1])
        width[ok] = np.min(sides, axis=1)
    np.maximum.at(out, hit[owner], width)
    return out


def penetration_depth(table, poses):
    """Penetration depth (N,) in metres of the moving part into the fixed parts (0 if none).

    Parameters
    ----------
    table : FeatureTable
    poses : (N, 3) ndarray, (x [m], y [m], theta [rad])
    """
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    if q.ndim != 2 or q.shape[1] != 3:
        raise ValueError(f"poses must be (N, 3), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("poses must be finite (no NaN or inf)")
    shapes = _shapes(table)
    world = table.world_moving_vertices(q)
    c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
    rx = shapes.f_pts[None, :, 0] - q[:, 0:1]
    ry = shapes.f_pts[None, :, 1] - q[:, 1:2]
    body = np.empty((len(q), len(shapes.f_pts), 2))
    body[..., 0] = c * rx + s * ry
    body[..., 1] = -s * rx + c * ry
    depth = _vertex_depth(shapes, world, body)
    none = np.flatnonzero(depth == 0.0)
    if len(none) and shapes.sat is not None:  # touching or apart (the common case): no GEOS overlay
        none = none[~_separated(shapes.sat, q[none], world[none])]
    if len(none):
        depth[none] = _crossing_depth(shapes, world[none])
    return depth


def clearance(table, poses):
    """Distance (N,) in metres between the moving part at each pose and the fixed parts
    (0 where they touch or overlap)."""
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    if q.ndim != 2 or q.shape[1] != 3 or not np.all(np.isfinite(q)):
        raise ValueError(f"poses must be finite (N, 3), got shape {q.shape}")
    return shapely.distance(_shapes(table).fixed, shapely.polygons(table.world_moving_vertices(q)))


def collides(table, poses, tol=COLLISION_TOL):
    """True (N,) where the moving part penetrates a fixed part deeper than ``tol`` metres."""
    return penetration_depth(table, poses) > tol
