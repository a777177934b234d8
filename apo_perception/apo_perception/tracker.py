"""Stereo ICP tracker: per frame, a 6-DoF pose per part and the moving part's planar pose.

Pipeline per frame (stage times in ``FrameResult.stage_ms``):

1. ``disparity``: match the rows that the parts' predicted boxes cover;
2. ``cloud``: back-project, move into the world by the current camera estimate and crop
   per part (rasterised footprints in the world plane);
3. ``icp``: fixed parts first (each gives ``T_world_cam``; their weighted mean defines the
   assembly plane), then the moving part, each initialised from its previous pose;
4. ``global``: only when the moving part is lost: FPFH + RANSAC on the working volume,
   refined by ICP and gated like a tracked pose.

A pose is trusted only if it passes every gate (points, fitness, RMSE, lying flat on the
plane); an untrusted frame keeps no pose, and the next frame re-acquires globally.
"""

import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np
import shapely

from apo_perception.camera import pose_matrix, transform_points
from apo_perception.icp import PartModel, evaluate, fixture_model, global_register, icp
from apo_perception.prisms import scene_prisms
from apo_perception.planar import refine_planar
from apo_perception.stereo import Matcher, StereoConfig, backproject, disparity_range, drop_discontinuities

GRID_CELL_M = 0.0005


@dataclass(frozen=True)
class TrackerConfig:
    """Tracker parameters (SI units)."""

    stereo_method: str = "bm"
    max_corr_m: float = 0.0025
    icp_iterations: int = 15
    fixed_margin_m: float = 0.002  # fixed crops: footprint dilated by this
    moving_margin_m: float = 0.010  # moving crop: predicted footprint dilated by this
    table_clear_m: float = 0.0015  # points below this height belong to the table
    fixed_clear_m: float = 0.0012  # fixed surface band excluded from the moving crop
    max_fixed_points: int = 2500
    max_moving_points: int = 5000
    min_points: int = 200
    min_fitness: float = 0.93
    max_rmse_m: float = 0.0012
    max_tilt_deg: float = 2.0
    max_height_m: float = 0.002
    max_step_m: float = 0.03  # larger jumps between trusted frames are not believed by ICP
    global_attempts: int = 3
    jump_px: float = 3.0  # disparity jumps: pixels next to them are dropped
    planar_refine: bool = True
    max_refine_shift_m: float = 0.002
    seed: int = 0


@dataclass(frozen=True)
class Quality:
    """Fit quality of one part in one frame."""

    fitness: float
    rmse: float
    points: int
    trusted: bool
    source: str = "icp"  # icp | global | none


@dataclass
class FrameResult:
    """One frame: the moving part's planar pose (or None) and everything behind it."""

    t: float
    moving: str = ""
    planar: np.ndarray = None  # (x, y, theta) in the world, None if untrustworthy
    T_cam_part: dict = field(default_factory=dict)  # part name -> (4, 4)
    quality: dict = field(default_factory=dict)  # part name -> Quality
    stage_ms: dict = field(default_factory=dict)

    @property
    def trusted(self):
        return self.planar is not None


def planar_from_matrix(T):
    """(x, y, theta), height z [m] and tilt [rad] of a 4x4 world pose."""
    R = T[:3, :3]
    theta = math.atan2(R[1, 0], R[0, 0])
    tilt = math.acos(max(-1.0, min(1.0, R[2, 2])))
    return np.array([T[0, 3], T[1, 3], theta]), float(T[2, 3]), tilt


def mean_transform(Ts, weights):
    """Weighted mean of nearby rigid transforms (SVD re-orthonormalised)."""
    w = np.asarray(weights, float) / np.sum(weights)
    R = sum(wi * T[:3, :3] for wi, T in zip(w, Ts, strict=True))
    u, _, vt = np.linalg.svd(R)
    out = np.eye(4)
    out[:3, :3] = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    out[:3, 3] = sum(wi * T[:3, 3] for wi, T in zip(w, Ts, strict=True))
    return out


class WorldGrid:
    """Rasterised footprints in the world plane for fast point-in-polygon crops."""

    def __init__(self, lo, hi, cell=GRID_CELL_M):
        self.lo, self.cell = np.asarray(lo, float), cell
        self.shape = (int(math.ceil((hi[1] - lo[1]) / cell)) + 1, int(math.ceil((hi[0] - lo[0]) / cell)) + 1)

    def mask(self, polygon, margin):
        m = np.zeros(self.shape, np.uint8)
        geom = shapely.Polygon(polygon).buffer(margin, join_style="mitre") if margin > 0 else shapely.Polygon(polygon)
        for g in shapely.get_parts(geom):
            ring = ((np.asarray(g.exterior.coords) - self.lo) / self.cell).round().astype(np.int32)
            cv2.fillPoly(m, [ring], 1)
        return m.astype(bool)

    def lookup(self, mask, xy):
        ij = np.floor((xy - self.lo) / self.cell).astype(np.int64)
        ok = (ij[:, 0] >= 0) & (ij[:, 1] >= 0) & (ij[:, 0] < self.shape[1]) & (ij[:, 1] < self.shape[0])
        out = np.zeros(len(xy), bool)
        out[ok] = mask[ij[ok, 1], ij[ok, 0]]
        return out


def _subsample(pts, n, rng):
    return pts if len(pts) <= n else pts[rng.choice(len(pts), n, replace=False)]


class Tracker:
    """Tracks one scene's parts through a stereo sequence (see the module docstring).

    ``rig`` carries the intrinsics and the *prior* ``T_world_left`` (refined per frame
    by the fixed parts); ``initial_pose`` is a rough (x, y, theta) of the moving part
    or None (then the first frame is registered globally).
    """

    def __init__(self, scene, rig, config=None, initial_pose=None):
        config = config or TrackerConfig()
        self.scene, self.rig, self.config = scene, rig, config
        prisms = scene_prisms(scene)
        self.moving = PartModel.build(prisms[0])
        self.fixed = [PartModel.build(p) for p in prisms[1:]]
        self.fixture = fixture_model(self.fixed)
        self.height = prisms[0].z1
        fixed_pts = np.concatenate([b.polygon for b in scene.fixed])
        reach = float(np.ptp(scene.moving.polygon, axis=0).max()) + 0.02
        lo, hi = fixed_pts.min(axis=0) - reach, fixed_pts.max(axis=0) + reach
        self.grid = WorldGrid(lo, hi)
        self.work_box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, self.height)])
        own = [self.grid.mask(b.polygon, 0.0) for b in scene.fixed]
        self.fixed_masks = [
            self.grid.mask(b.polygon, config.fixed_margin_m) & ~np.any([o for j, o in enumerate(own) if j != k] or [np.zeros_like(own[0])], axis=0)
            for k, b in enumerate(scene.fixed)
        ]
        self.fixed_band = np.any([self.grid.mask(b.polygon, config.fixed_clear_m) for b in scene.fixed], axis=0)
        dmin, dnum = disparity_range(rig, self.work_box)
        self.matcher = Matcher(StereoConfig(config.stereo_method, dmin, dnum))
        self.T_world_cam = np.asarray(rig.T_world_left, float).copy()
        self.last = None if initial_pose is None else np.asarray(initial_pose, float)
        self.prev = None
        self.lost = initial_pose is None
        self.rng = np.random.default_rng(config.seed)
        self._fixture_vis = None

    # ---- helpers -------------------------------------------------------------------

    def _window(self, boxes):
        """Image (rows, cols) ranges covering world boxes (list of (8, 3))."""
        cam = transform_points(np.linalg.inv(self.T_world_cam), np.concatenate(boxes))
        u = self.rig.fx * cam[:, 0] / cam[:, 2] + self.rig.cx
        v = self.rig.fy * cam[:, 1] / cam[:, 2] + self.rig.cy
        r0 = int(np.clip(np.floor(v.min()) - 2, 0, self.rig.height))
        r1 = int(np.clip(np.ceil(v.max()) + 3, 0, self.rig.height))
        c0 = int(np.clip(np.floor(u.min()) - 2, 0, self.rig.width))
        c1 = int(np.clip(np.ceil(u.max()) + 3, 0, self.rig.width))
        return (r0, max(r1, r0 + 1)), (c0, max(c1, c0 + 1))

    def _moving_box(self, pose, margin):
        poly = transform_points(pose_matrix(*pose), np.column_stack([self.moving.prism.polygon, np.zeros(len(self.moving.prism.polygon))]))
        lo, hi = poly[:, :2].min(axis=0) - margin, poly[:, :2].max(axis=0) + margin
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, self.height)])

    def _predict(self):
        if self.last is None:
            return None
        if self.prev is None:
            return self.last
        step = self.last - self.prev
        if np.hypot(step[0], step[1]) > self.config.max_step_m / 2:
            return self.last
        return self.last + step

    def _gate(self, fit, T_world_part):
        c = self.config
        planar, z, tilt = planar_from_matrix(T_world_part)
        ok = (
            fit.points >= c.min_points and fit.fitness >= c.min_fitness and fit.rmse <= c.max_rmse_m
            and abs(z) <= c.max_height_m and tilt <= math.radians(c.max_tilt_deg)
        )
        return ok, planar

    # ---- per frame -------------------------------------------------------------------

    def step(self, t, left, right):
        """Track one rectified stereo pair (mono8); returns a ``FrameResult``."""
        c = self.config
        res = FrameResult(float(t), self.moving.prism.name)
        pred = None if self.lost else self._predict()
        t0 = time.perf_counter()
        boxes = [self.work_box] if pred is None else [self._fixed_box(), self._moving_box(pred, c.moving_margin_m)]
        disp = self.matcher.compute(left, right, *self._window(boxes))
        t1 = time.perf_counter()
        cam_pts, _ = backproject(self.rig, drop_discontinuities(disp, c.jump_px))
        world = transform_points(self.T_world_cam, cam_pts)
        z = world[:, 2]
        keep = (z > c.table_clear_m) & (z < self.height + 0.003)
        cam_pts, world = cam_pts[keep], world[keep]
        fixed_crops = []
        not_moving = None
        if pred is not None:
            pm = self.grid.mask(self.moving.prism.polygon @ _rot(pred[2]).T + pred[:2], 0.003)
            not_moving = ~self.grid.lookup(pm, world[:, :2])
        low = world[:, 2] < self.scene.thickness + 0.003
        for k in range(len(self.fixed)):
            sel = low & self.grid.lookup(self.fixed_masks[k], world[:, :2])
            if not_moving is not None:
                sel &= not_moving
            fixed_crops.append(_subsample(cam_pts[sel], c.max_fixed_points, self.rng))
        band = self.grid.lookup(self.fixed_band, world[:, :2]) & (world[:, 2] < self.scene.thickness + c.fixed_clear_m)
        t2 = time.perf_counter()
        self._track_fixed(fixed_crops, res)
        # the world points of the moving crop, with the refined camera pose
        world = transform_points(self.T_world_cam, cam_pts)
        free = world[~band]
        t3 = time.perf_counter()
        fit, source = None, "icp"
        if pred is not None:
            box = self._moving_box(pred, c.moving_margin_m)
            inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
            crop = _subsample(free[inbox], c.max_moving_points, self.rng)
            T0 = pose_matrix(*pred)
            vis = self.moving.visible(np.linalg.inv(self.T_world_cam) @ T0)
            fit = icp(self.moving, crop, T0, c.max_corr_m, c.icp_iterations, vis)
            ok, planar = self._gate(fit, fit.T)
            if not ok:
                fit = None
        t4 = time.perf_counter()
        if fit is None:
            fit, planar, source = self._reacquire(free)
        t5 = time.perf_counter()
        name = self.moving.prism.name
        if fit is not None and c.planar_refine:
            planar = self._refine(free, planar)
        if fit is not None:
            planar = self._unwrap(planar)
            res.planar = planar
            res.T_cam_part[name] = np.linalg.inv(self.T_world_cam) @ fit.T
            res.quality[name] = Quality(fit.fitness, fit.rmse, fit.points, True, source)
            self.prev, self.last, self.lost = (self.last if not self.lost else None), planar, False
        else:
            res.quality[name] = Quality(0.0, float("nan"), 0, False, "none")
            self.lost, self.prev = True, None
        res.stage_ms = {
            "disparity": 1e3 * (t1 - t0), "cloud": 1e3 * (t2 - t1), "icp": 1e3 * ((t3 - t2) + (t4 - t3)),
            "global": 1e3 * (t5 - t4),
        }
        return res

    def _refine(self, free, planar):
        """Planar (x, y, theta) from the wall points near the fitted pose (see ``planar``)."""
        box = self._moving_box(planar, 0.004)
        inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
        out = refine_planar(self.moving.prism.polygon, self.height, free[inbox], planar)
        if out is None:
            return planar
        q = out[0]
        if np.hypot(*(q[:2] - planar[:2])) > self.config.max_refine_shift_m or abs(_wrap(q[2] - planar[2])) > 0.03:
            return planar
        return q

    def _fixed_box(self):
        pts = np.concatenate([b.polygon for b in self.scene.fixed])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, self.scene.thickness)])

    def _track_fixed(self, crops, res):
        """Register the fixed parts jointly (one rigid fixture) -> ``T_world_cam``; per-part quality."""
        c = self.config
        crop = np.concatenate(crops)
        T0 = np.linalg.inv(self.T_world_cam)  # fixture frame = world
        if self._fixture_vis is None:
            self._fixture_vis = self.fixture.visible(T0)
        fit = icp(self.fixture, crop, T0, c.max_corr_m, c.icp_iterations, self._fixture_vis) if len(crop) else None
        ok = fit is not None and fit.points >= c.min_points and fit.fitness >= c.min_fitness and fit.rmse <= c.max_rmse_m
        if ok:
            self.T_world_cam = np.linalg.inv(fit.T)
        T_cam_world = np.linalg.inv(self.T_world_cam)
        for m, part in zip(self.fixed, crops, strict=True):
            name = m.prism.name
            res.T_cam_part[name] = T_cam_world
            q = evaluate(m, part, T_cam_world, c.max_corr_m)
            res.quality[name] = Quality(q[0], q[1], len(part), ok and len(part) > 0)

    def _reacquire(self, free):
        """Global registration of the moving part in the working volume (the points off the fixture).

        Each RANSAC result and its half-turn about the footprint centroid (symmetric parts
        match both ways) is refined by ICP on the local crop and gated; the best fitness
        wins, ties broken by closeness to the last trusted pose.
        """
        c = self.config
        best = None
        centroid = self.moving.prism.polygon.mean(axis=0)
        half_turn = pose_matrix(*(centroid - _rot(math.pi) @ centroid), math.pi)
        for k in range(c.global_attempts):
            T = global_register(self.moving, free, seed=c.seed + k)
            if T is None:
                continue
            for T0 in (T, T @ half_turn):
                fit = self._local_fit(free, T0)
                if fit is None:
                    continue
                ok, planar = self._gate(fit, fit.T)
                if not ok:
                    continue
                score = round(fit.fitness, 2)
                if self.last is not None:
                    score -= 0.02 * abs(_wrap(planar[2] - self.last[2])) + 0.2 * np.hypot(*(planar[:2] - self.last[:2]))
                if best is None or score > best[0]:
                    best = (score, fit, planar)
        if best is None:
            return None, None, "none"
        return best[1], best[2], "global"

    def _local_fit(self, free, T0):
        """ICP from a 4x4 world pose on the crop around it (twice: the crop follows the fit)."""
        c = self.config
        fit = None
        for _ in range(2):
            pose, _, tilt = planar_from_matrix(T0)
            if tilt > math.radians(30):
                return None
            box = self._moving_box(pose, c.moving_margin_m)
            inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
            if inbox.sum() < c.min_points:
                return None
            fit = icp(self.moving, _subsample(free[inbox], c.max_moving_points, self.rng), T0, c.max_corr_m, c.icp_iterations)
            T0 = fit.T
        return fit

    def _unwrap(self, planar):
        if self.last is not None:
            planar = planar.copy()
            planar[2] = self.last[2] + _wrap(planar[2] - self.last[2])
        return planar


def _rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi
