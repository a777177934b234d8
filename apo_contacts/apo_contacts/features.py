"""Precomputed feature arrays of a scene: vertices, edges, normals, convexity, seams.

Conventions (../shared/notes/cspace-math.md 1.1): polygons CCW, edge i runs v_i -> v_(i+1),
its cw vertex is v_i, direction angle beta, outward normal n = (sin beta, -cos beta).
Moving-part quantities are in the body frame, fixed-part ones in the world frame.
"""

import functools

import numpy as np
import shapely

SEAM_TOL = 1e-9  # a fixed vertex/edge midpoint this close to another fixed part's boundary is a seam


def _per_name(method):
    """A topology lookup kept per table and name: the topology never changes, and selection and
    segmentation ask the same few thousand times per log."""
    attr = "_memo_" + method.__name__

    @functools.wraps(method)
    def lookup(self, name):
        memo = self.__dict__.get(attr)
        if memo is None:
            memo = self.__dict__[attr] = {}
        hit = memo.get(name)
        if hit is None:
            hit = memo[name] = method(self, name)
        return hit

    return lookup


class FeatureTable:
    """Flat numpy arrays over every feature of a scene, with their names, for vectorized tests."""

    def __init__(self, scene):
        self.scene = scene
        m = scene.moving
        self.moving_name = m.name
        self.mv = m.polygon.copy()  # (n, 2) body coordinates
        n = len(self.mv)
        self.m_start = np.arange(n)
        self.m_end = (self.m_start + 1) % n
        d = self.mv[self.m_end] - self.mv[self.m_start]
        self.m_len = np.hypot(d[:, 0], d[:, 1])
        self.m_dir = d / self.m_len[:, None]
        self.m_alpha = np.arctan2(self.m_dir[:, 1], self.m_dir[:, 0])
        self.m_normal = np.stack([self.m_dir[:, 1], -self.m_dir[:, 0]], axis=1)
        self.m_convex = _convex(self.m_dir)
        self.mv_names = [f"{m.name}/v{i}" for i in range(n)]
        self.me_names = [f"{m.name}/e{i}" for i in range(n)]
        self.m_radius = float(np.max(np.hypot(self.mv[:, 0], self.mv[:, 1])))

        fv, fv_names, fv_convex, fs, fe, fe_names, owner_v, owner_e = [], [], [], [], [], [], [], []
        for k, b in enumerate(scene.fixed):
            p = b.polygon
            nb = len(p)
            dirs = p[(np.arange(nb) + 1) % nb] - p
            dirs = dirs / np.hypot(dirs[:, 0], dirs[:, 1])[:, None]
            offset = len(fv)
            fv.extend(p)
            fv_convex.extend(_convex(dirs))
            fv_names.extend(f"{b.name}/v{i}" for i in range(nb))
            fe_names.extend(f"{b.name}/e{i}" for i in range(nb))
            fs.extend(offset + np.arange(nb))
            fe.extend(offset + (np.arange(nb) + 1) % nb)
            owner_v.extend([k] * nb)
            owner_e.extend([k] * nb)
        self.fv = np.array(fv, dtype=float)  # (M, 2) world
        self.fv_names = fv_names
        self.fv_convex = np.array(fv_convex, dtype=bool)
        self.f_start = np.array(fs, dtype=int)
        self.f_end = np.array(fe, dtype=int)
        d = self.fv[self.f_end] - self.fv[self.f_start]
        self.f_len = np.hypot(d[:, 0], d[:, 1])
        self.f_dir = d / self.f_len[:, None]
        self.f_beta = np.arctan2(self.f_dir[:, 1], self.f_dir[:, 0])
        self.f_normal = np.stack([self.f_dir[:, 1], -self.f_dir[:, 0]], axis=1)
        self.fe_names = fe_names
        self.fv_owner = np.array(owner_v, dtype=int)
        self.fe_owner = np.array(owner_e, dtype=int)
        self.fv_seam, self.fe_seam = self._seams()
        self._index = {name: ("mv", i) for i, name in enumerate(self.mv_names)}
        self._index.update({name: ("me", i) for i, name in enumerate(self.me_names)})
        self._index.update({name: ("fv", i) for i, name in enumerate(self.fv_names)})
        self._index.update({name: ("fe", i) for i, name in enumerate(self.fe_names)})

    def _seams(self):
        rings = [shapely.LinearRing(b.polygon) for b in self.scene.fixed]
        fv_seam = np.zeros(len(self.fv), dtype=bool)
        fe_seam = np.zeros(len(self.f_start), dtype=bool)
        if len(rings) < 2:
            return fv_seam, fe_seam
        mids = 0.5 * (self.fv[self.f_start] + self.fv[self.f_end])
        for k, ring in enumerate(rings):
            others_v = self.fv_owner != k
            dv = shapely.distance(ring, shapely.points(self.fv))
            fv_seam |= others_v & (dv <= SEAM_TOL)
            de = shapely.distance(ring, shapely.points(mids))
            fe_seam |= (self.fe_owner != k) & (de <= SEAM_TOL)
        return fv_seam, fe_seam

    def index(self, name):
        """('mv'|'me'|'fv'|'fe', index) of a feature name; KeyError for an unknown one."""
        return self._index[name]

    @_per_name
    def moving_edge_vertices(self, edge_name):
        i = self.index(edge_name)[1]
        return (self.mv_names[self.m_start[i]], self.mv_names[self.m_end[i]])

    @_per_name
    def fixed_edge_vertices(self, edge_name):
        i = self.index(edge_name)[1]
        return (self.fv_names[self.f_start[i]], self.fv_names[self.f_end[i]])

    @_per_name
    def moving_vertex_edges(self, vertex_name):
        """(incoming, outgoing) edge names at a moving vertex."""
        i = self.index(vertex_name)[1]
        n = len(self.mv)
        return (self.me_names[(i - 1) % n], self.me_names[i])

    @_per_name
    def fixed_vertex_edges(self, vertex_name):
        """(incoming, outgoing) edge names at a fixed vertex."""
        i = self.index(vertex_name)[1]
        incoming = int(np.flatnonzero(self.f_end == i)[0])
        outgoing = int(np.flatnonzero(self.f_start == i)[0])
        return (self.fe_names[incoming], self.fe_names[outgoing])

    @_per_name
    def moving_vertex_neighbours(self, vertex_name):
        """Names of the two moving vertices adjacent to one (the other ends of its edges)."""
        i = self.index(vertex_name)[1]
        n = len(self.mv)
        return (self.mv_names[(i - 1) % n], self.mv_names[(i + 1) % n])

    @_per_name
    def fixed_vertex_neighbours(self, vertex_name):
        """Names of the fixed vertices joined to one by an edge."""
        i = self.index(vertex_name)[1]
        return tuple(self.fv_names[j] for j in np.concatenate([self.f_end[self.f_start == i], self.f_start[self.f_end == i]]))

    @_per_name
    def moving_edges_adjacent(self, edge_name):
        """Names of the moving edges that share a vertex with one."""
        i = self.index(edge_name)[1]
        n = len(self.mv)
        return (self.me_names[(i - 1) % n], self.me_names[(i + 1) % n])

    @_per_name
    def fixed_edges_adjacent(self, edge_name):
        """Names of the fixed edges that share a vertex with one."""
        i = self.index(edge_name)[1]
        ends = {int(self.f_start[i]), int(self.f_end[i])}
        return tuple(self.fe_names[j] for j in range(len(self.f_start))
                     if j != i and (int(self.f_start[j]) in ends or int(self.f_end[j]) in ends))

    def world_moving_vertices(self, poses):
        """World positions (N, n, 2) of the moving vertices at poses (N, 3)."""
        poses = np.atleast_2d(poses)
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        out = np.empty((len(poses), len(self.mv), 2))  # filled in place: np.stack costs more on few poses
        out[..., 0] = c * self.mv[None, :, 0] - s * self.mv[None, :, 1] + poses[:, 0:1]
        out[..., 1] = s * self.mv[None, :, 0] + c * self.mv[None, :, 1] + poses[:, 1:2]
        return out


def _convex(dirs):
    """Per vertex i: is the interior angle < pi (incoming dir i-1, outgoing dir i, CCW polygon)."""
    incoming = np.roll(dirs, 1, axis=0)
    cross = incoming[:, 0] * dirs[:, 1] - incoming[:, 1] * dirs[:, 0]
    return cross > 0
