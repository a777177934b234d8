"""Planar geometry for the simulation: placing polygons and path penetration depth
(the convex decomposition of its collision shapes is apo_contacts.polygons.convex_pieces)."""

import numpy as np
import shapely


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
