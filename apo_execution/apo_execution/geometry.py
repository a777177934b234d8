"""Planar geometry for the simulation: convex decomposition and path penetration depth."""

import numpy as np
import shapely

CONVEX_TOL = 1e-12  # relative area slack when testing a merged piece for convexity


def convex_pieces(polygon):
    """Split a simple CCW polygon (n, 2) into convex CCW polygons (list of (k, 2) arrays).

    Constrained Delaunay triangles merged greedily across shared diagonals while the union
    stays convex (Hertel-Mehlhorn): at most 4x the optimal number of pieces.
    """
    poly = shapely.Polygon(np.asarray(polygon, dtype=float))
    if _is_convex(poly):
        return [np.asarray(polygon, dtype=float)]
    pieces = list(shapely.get_parts(shapely.constrained_delaunay_triangles(poly)))
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                if pieces[i].intersection(pieces[j]).length <= 0:
                    continue  # no shared edge
                u = shapely.union(pieces[i], pieces[j])
                if u.geom_type == "Polygon" and _is_convex(u):
                    pieces[i] = shapely.normalize(u)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [_ccw_coords(p) for p in pieces]


def _is_convex(poly):
    return poly.convex_hull.area <= poly.area * (1 + CONVEX_TOL) + 1e-18


def _ccw_coords(poly):
    poly = shapely.orient_polygons(shapely.simplify(poly, 0.0))
    return np.asarray(poly.exterior.coords)[:-1]


def place(polygon, pose):
    """World coordinates (n, 2) of a body polygon at pose (x, y, theta)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return np.asarray(polygon) @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2])


def penetration_depth(table, poses):
    """Penetration depth (N,) in metres of the moving part at poses (N, 3); 0 when free.

    Uses apo_contacts.collision when present; otherwise the deepest vertex of either part
    inside the other (exact for the vertex-in-polygon overlaps of polygons near contact).
    """
    try:
        from apo_contacts.collision import penetration_depth as pd
    except ImportError:
        return _vertex_depth(table.scene, np.atleast_2d(poses))
    return np.asarray(pd(table, np.atleast_2d(poses)), dtype=float)


def _vertex_depth(scene, poses):
    moving = scene.moving.polygon
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    wx = c[:, None] * moving[None, :, 0] - s[:, None] * moving[None, :, 1] + poses[:, 0:1]
    wy = s[:, None] * moving[None, :, 0] + c[:, None] * moving[None, :, 1] + poses[:, 1:2]
    depth = np.zeros(len(poses))
    mov_polys = shapely.polygons(np.stack([wx, wy], axis=2))
    for body in scene.fixed:
        fixed = shapely.Polygon(body.polygon)
        inside = shapely.contains_xy(fixed, wx, wy)
        if inside.any():
            d = shapely.distance(fixed.exterior, shapely.points(wx, wy))
            depth = np.maximum(depth, np.where(inside, d, 0.0).max(axis=1))
        # fixed vertices inside the moving part
        fv = body.polygon
        for k in range(len(fv)):
            pt = shapely.Point(fv[k])
            inside_m = shapely.contains(mov_polys, pt)
            if inside_m.any():
                d = shapely.distance(shapely.get_exterior_ring(mov_polys), pt)
                depth = np.maximum(depth, np.where(inside_m, d, 0.0))
    return depth
