"""Parts as prisms: the scene's polygons extruded along z (world z up, plane z = 0).

A fixed part spans z in [0, thickness]; the moving part is taller (``moving_height``,
default 2 x thickness), as a peg held by a hand stands proud of the fixture, so its side
walls stay visible above the fixed parts. Meshes (for rendering) and surface samples with
normals (for ICP) are both built here, so the tracker's model is the rendered geometry.
"""

from dataclasses import dataclass

import numpy as np
import shapely

MOVING_HEIGHT_FACTOR = 2.0  # moving prism height / scene thickness (when the scene says nothing)
MODEL_SPACING_M = 0.0015  # surface sample spacing of the ICP models


@dataclass(frozen=True)
class Prism:
    """A polygon (n, 2) in the part's own frame, extruded over z0 <= z <= z1 [m]."""

    name: str
    polygon: np.ndarray
    z0: float
    z1: float
    moving: bool = False


def moving_height(scene):
    """Height [m] of the moving prism: ``scene.extra['moving_height']`` or 2 x thickness."""
    return float(scene.extra.get("moving_height", MOVING_HEIGHT_FACTOR * scene.thickness))


def scene_prisms(scene):
    """The moving prism first, then the fixed ones (fixed polygons are in the world frame)."""
    out = [Prism(scene.moving.name, scene.moving.polygon, 0.0, moving_height(scene), True)]
    out += [Prism(b.name, b.polygon, 0.0, scene.thickness) for b in scene.fixed]
    return out


def edge_normals(polygon):
    """Outward unit normals (n, 2) of the edges v_i -> v_{i+1} of a CCW polygon."""
    d = np.roll(polygon, -1, axis=0) - polygon
    n = np.stack([d[:, 1], -d[:, 0]], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def prism_mesh(prism):
    """Triangle mesh of the top and side faces with texture coordinates in [0, 1].

    Returns vertices (V, 3), indices (T*3,), uvs (V, 2), normals (V, 3); faces are
    unshared (flat shading). The bottom face lies on the table and is never seen.
    """
    poly = np.asarray(prism.polygon, float)
    lo = poly.min(axis=0)
    span = texture_span(prism)
    verts, uvs, norms, idx = [], [], [], []
    tris = shapely.constrained_delaunay_triangles(shapely.Polygon(poly))
    for tri in shapely.get_parts(tris):
        c = np.asarray(tri.exterior.coords)[:3]
        area = (c[1, 0] - c[0, 0]) * (c[2, 1] - c[0, 1]) - (c[1, 1] - c[0, 1]) * (c[2, 0] - c[0, 0])
        if area < 0:
            c = c[::-1]
        base = len(verts)
        for x, y in c:
            verts.append([x, y, prism.z1])
            uvs.append([(x - lo[0]) / span, (y - lo[1]) / span])
            norms.append([0.0, 0.0, 1.0])
        idx += [base, base + 1, base + 2]
    n2 = edge_normals(poly)
    perim = 0.0
    for i, a in enumerate(poly):
        b = poly[(i + 1) % len(poly)]
        length = float(np.linalg.norm(b - a))
        u0, u1 = perim / span, (perim + length) / span
        perim += length
        base = len(verts)
        for (x, y), z, u in ((a, prism.z0, u0), (b, prism.z0, u1), (b, prism.z1, u1), (a, prism.z1, u0)):
            verts.append([x, y, z])
            uvs.append([u, (z - prism.z0) / span])
            norms.append([n2[i, 0], n2[i, 1], 0.0])
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return np.array(verts), np.array(idx, dtype=int), np.array(uvs), np.array(norms)


def texture_span(prism):
    """Length [m] that the texture image covers: the perimeter (>= the top face's extent)."""
    poly = np.asarray(prism.polygon, float)
    perimeter = float(np.sum(np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)))
    return max(perimeter, prism.z1 - prism.z0)


def sample_surface(prism, spacing=MODEL_SPACING_M):
    """Points (N, 3) on the top face and side walls on a grid of ``spacing`` [m], with normals (N, 3)."""
    poly = np.asarray(prism.polygon, float)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    gx = np.arange(lo[0] + spacing / 2, hi[0], spacing)
    gy = np.arange(lo[1] + spacing / 2, hi[1], spacing)
    xx, yy = np.meshgrid(gx, gy)
    inside = shapely.contains_xy(shapely.Polygon(poly), xx.ravel(), yy.ravel())
    top = np.stack([xx.ravel()[inside], yy.ravel()[inside], np.full(inside.sum(), prism.z1)], axis=1)
    pts, nrm = [top], [np.tile([0.0, 0.0, 1.0], (len(top), 1))]
    n2 = edge_normals(poly)
    zs = np.arange(prism.z0 + spacing / 2, prism.z1, spacing)
    for i, a in enumerate(poly):
        b = poly[(i + 1) % len(poly)]
        length = float(np.linalg.norm(b - a))
        s = np.arange(spacing / 2, length, spacing) / length
        ss, zz = np.meshgrid(s, zs)
        xy = a + ss.ravel()[:, None] * (b - a)
        pts.append(np.column_stack([xy, zz.ravel()]))
        nrm.append(np.tile([n2[i, 0], n2[i, 1], 0.0], (len(xy), 1)))
    return np.concatenate(pts), np.concatenate(nrm)
