"""Planar polygon helpers: orientation, convexity and a convex decomposition."""

import numpy as np


def convex_pieces(polygon):
    """Convex ccw pieces [(k, 2)] tiling a simple polygon (n, 2) (either orientation): the polygon
    itself when convex, else its ear triangles merged across shared diagonals while the union
    stays convex (Hertel-Mehlhorn). ValueError when no ear is found (not simple)."""
    ring = ccw(polygon)
    return [ring] if is_convex(ring) else _merged_ears(ring)


def ccw(ring):
    """Vertices (n, 2) of a ring without a repeated end, counter-clockwise."""
    ring = np.asarray(ring, dtype=float)
    if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    area2 = np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
    return ring if area2 >= 0 else ring[::-1]


def is_convex(ring):
    """True if a ccw ring (n, 2) turns left or goes straight at every vertex."""
    e = np.roll(ring, -1, axis=0) - ring
    return bool(np.all(e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1) >= 0))


def _ears(ring):
    """Index triangles [(i, j, k)] tiling a simple ccw polygon (ear clipping, the smallest ear
    first: small features such as teeth come off as their own triangles, the body stays whole;
    a straight-through vertex they leave behind is dropped)."""
    idx, out = list(range(len(ring))), []
    while len(idx) > 3:
        p = ring[idx]
        a, c = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        area2 = _cross(p - a, c - a)
        straight = np.flatnonzero((area2 == 0.0) & (np.sum((p - a) * (c - p), axis=1) > 0))
        if len(straight):
            del idx[int(straight[0])]
            continue
        cand = np.flatnonzero(area2 > 0)  # convex corners
        tri = np.stack([a[cand], p[cand], c[cand]], axis=1)  # (K, 3, 2)
        edge = np.roll(tri, -1, axis=1) - tri
        rel = p[None, :, None, :] - tri[:, None, :, :]  # (K, m, 3, 2): every point from each corner
        inside = np.all(edge[:, None, :, 0] * rel[..., 1] - edge[:, None, :, 1] * rel[..., 0] >= 0, axis=2)
        corner = np.any(np.all(p[None, :, None, :] == tri[:, None, :, :], axis=3), axis=2)  # the ear's own points
        ears = cand[~np.any(inside & ~corner, axis=1)]
        if not len(ears):
            raise ValueError("polygon is not simple")
        k = int(ears[np.argmin(area2[ears])])
        out.append([idx[k - 1], idx[k], idx[(k + 1) % len(idx)]])
        del idx[k]
    return out + [list(idx)]


def _cross(u, v):
    return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]


def _merged_ears(ring):
    """convex_pieces of a non-convex ccw ring. Few pieces with tight boxes keep collision's
    separating-axis test cheap where a polygon has many vertices far from contact."""
    pieces = _ears(ring)
    merged = True
    while merged:
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                union = _union_across_diagonal(pieces[a], pieces[b])
                if union is not None and is_convex(ring[union]):
                    pieces[a] = union
                    del pieces[b]
                    merged = True
                    break
            if merged:
                break
    return [ring[p] for p in pieces]


def _union_across_diagonal(pa, pb):
    """The ccw index ring of pieces pa and pb joined along an edge they share (i -> j in pa,
    j -> i in pb), or None when they share none."""
    for k in range(len(pa)):
        i, j = pa[k], pa[(k + 1) % len(pa)]
        for m in range(len(pb)):
            if pb[m] == j and pb[(m + 1) % len(pb)] == i:
                a = pa[k + 1 :] + pa[: k + 1]  # j ... i
                b = pb[m + 1 :] + pb[: m + 1]  # i ... j
                return a + b[1:-1]
    return None
