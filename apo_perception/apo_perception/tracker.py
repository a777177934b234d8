"""Stereo ICP tracker: per frame, a 6-DoF pose per part and the moving part's planar pose.

Pipeline per frame (stage times in ``FrameResult.stage_ms``):

1. ``disparity``: match the rows that the parts' predicted boxes cover;
2. ``cloud``: back-project, move into the world by the current camera estimate and crop
   per part (rasterised footprints in the world plane);
3. ``icp``: the fixed parts first, registered jointly as one rigid fixture (their frames are
   the world, so the fit is ``T_world_cam`` and defines the assembly plane) on all fixture
   points seen so far (this frame's and the earlier updates': the camera is static, so the
   estimate converges as evidence accumulates; no fit is judged against an earlier one), then the moving
   part, each initialised from its previous pose; the moving part's planar pose is then
   refined from its wall points (``planar``);
4. ``global``: only when the moving part is lost: FPFH + RANSAC on the working volume,
   refined by ICP and gated like a tracked pose.

Every distance threshold (cuts, ICP distances, gates, model spacing, grid cell, voxel)
comes from ``rig.RigScale``: the rig's pixel footprint and point noise at the working
distance, the noise re-measured on the fixture's top face at each fixture fit.

A pose is trusted only if it passes every gate (points, fitness, RMSE, lying flat on the
plane); an untrusted frame keeps no pose. A lost part is re-acquired globally; that pose is
only a hypothesis (the frame stays untrusted), and so is the next tracked frame while ICP
settles it; trust resumes after that, when the fit passes the gates.
"""

import math
import time
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import shapely

from apo_perception.camera import pose_matrix, transform_points
from apo_perception.icp import PartModel, evaluate_points, fixture_model, global_register, icp
from apo_perception.planar import refine_planar
from apo_perception.prisms import scene_prisms
from apo_perception.rig import rig_scale, robust_sigma
from apo_perception.stereo import Matcher, StereoConfig, backproject, disparity_range, drop_discontinuities

TRACK_SCALES = (2.0, 1.0)  # ICP stages from a predicted pose (local search and global use 4, 2, 1)
_D, _A = 0.004, math.radians(5.0)
LOCAL_STARTS = [(0, 0, -_A), (0, 0, _A), (_D, 0, 0), (-_D, 0, 0), (0, _D, 0), (0, -_D, 0), (0, 0, -2 * _A), (0, 0, 2 * _A)]


@dataclass(frozen=True)
class TrackerConfig:
    """Tracker parameters (SI units)."""

    stereo_method: str = "sgbm"  # 3-way SGBM: far better on slanted walls than BM, and fits the budget
    icp_iterations: int = 15
    fixed_margin_m: float = 0.002  # fixed crops: footprint dilated by this
    moving_margin_m: float = 0.010  # moving crop: predicted footprint dilated by this
    max_fixed_points: int = 1200
    max_moving_points: int = 3000
    min_points: int = 200
    min_fitness: float = 0.9
    max_tilt_deg: float = 4.0  # the planar refinement removes smaller tilts
    max_step_m: float = 0.03  # larger jumps between trusted frames are not believed by ICP
    global_attempts: int = 3
    max_search_gap: int = 8  # after failed global searches, at most this many frames until the next
    probation_frames: int = 1  # tracked frames after a re-acquisition that are not yet trusted
    fixture_every: int = 4  # frames between fixture (camera pose) updates; the fixture is static
    camera_window: int = 16  # fixture crops kept as camera evidence (all of a short sequence)
    camera_points: int = 3000  # earlier fixture points joined to each fixture fit
    planar_refine: bool = True
    max_refine_shift_m: float = 0.002
    min_coverage: float = 0.2  # of the top face (a hand may hide most of it)
    max_see_through: float = 0.08  # share of model points the camera sees behind
    seed: int = 0


@dataclass(frozen=True)
class Quality:
    """Fit quality of one part in one frame."""

    fitness: float
    rmse: float
    points: int
    trusted: bool
    source: str = "icp"  # icp | global | settling | underdetermined | held | none
    pos_std: float = float("nan")  # planar fit's largest (x, y) standard deviation [m] (``planar``)
    theta_std: float = float("nan")  # [rad]


@dataclass
class FrameResult:
    """One frame: the moving part's planar pose (or None) and everything behind it."""

    t: float
    moving: str = ""
    planar: np.ndarray = None  # (x, y, theta) in the world, None if untrustworthy
    estimate: np.ndarray = None  # the pose tracked on from, trusted or not (diagnostics)
    T_world_cam: np.ndarray = None  # the extrinsic estimate in use at this frame (4, 4)
    T_cam_part: dict = field(default_factory=dict)  # part name -> (4, 4)
    quality: dict = field(default_factory=dict)  # part name -> Quality
    stage_ms: dict = field(default_factory=dict)
    cpu_ms: float = 0.0  # process CPU time of the step (all threads)

    @property
    def trusted(self):
        return self.planar is not None


def planar_from_matrix(T):
    """(x, y, theta), height z [m] and tilt [rad] of a 4x4 world pose."""
    R = T[:3, :3]
    theta = math.atan2(R[1, 0], R[0, 0])
    tilt = math.acos(max(-1.0, min(1.0, R[2, 2])))
    return np.array([T[0, 3], T[1, 3], theta]), float(T[2, 3]), tilt


class WorldGrid:
    """Rasterised footprints in the world plane for fast point-in-polygon crops."""

    def __init__(self, lo, hi, cell):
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
        """Values of a grid image (bool or labels) at world points (N, 2); 0 outside the grid."""
        ij = np.floor((xy - self.lo) / self.cell).astype(np.int64)
        ok = (ij[:, 0] >= 0) & (ij[:, 1] >= 0) & (ij[:, 0] < self.shape[1]) & (ij[:, 1] < self.shape[0])
        out = np.zeros(len(xy), mask.dtype)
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
        self.height = prisms[0].z1
        fixed_pts = np.concatenate([b.polygon for b in scene.fixed])
        reach = 2 * float(np.ptp(scene.moving.polygon, axis=0).max()) + 0.02
        lo, hi = fixed_pts.min(axis=0) - reach, fixed_pts.max(axis=0) + reach
        self.base_scale = self.scale = rig_scale(rig, [*(lo + hi) / 2, scene.thickness], scene.thickness)
        self._noise = []  # measured top-face noise of the fixture fits [m]
        sc = self.scale
        self.moving = PartModel.build(prisms[0], sc.model_spacing)
        self.fixed = [PartModel.build(p, sc.model_spacing) for p in prisms[1:]]
        self.fixture = fixture_model(self.fixed)
        self.grid = WorldGrid(lo, hi, sc.grid_cell)
        self.work_box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, self.height)])
        own = [self.grid.mask(b.polygon, 0.0) for b in scene.fixed]
        self.fixed_masks = [
            self.grid.mask(b.polygon, max(config.fixed_margin_m, 4 * sc.footprint)) & ~np.any([o for j, o in enumerate(own) if j != k] or [np.zeros_like(own[0])], axis=0)
            for k, b in enumerate(scene.fixed)
        ]
        self.fixed_labels = np.zeros(self.grid.shape, np.uint8)
        for k, m in enumerate(self.fixed_masks):
            self.fixed_labels[m & (self.fixed_labels == 0)] = k + 1
        self.fixed_band = np.any([self.grid.mask(b.polygon, sc.fixed_clear) for b in scene.fixed], axis=0)
        self.corner_band = np.any([self.grid.mask(b.polygon, sc.corner_clear) for b in scene.fixed], axis=0)
        self.fixed_inner = np.any([self.grid.mask(b.polygon, -max(0.002, 4 * sc.footprint)) for b in scene.fixed], axis=0)
        self._matchers = {}
        self.T_world_cam = np.asarray(rig.T_world_left, float).copy()
        self.last = None if initial_pose is None else np.asarray(initial_pose, float)
        self.prev = None
        self.lost = initial_pose is None
        self.rng = np.random.default_rng(config.seed)
        self._fixture_vis = None
        self._frame, self._fixed_quality, self._cam_evidence, self._probation = -1, {}, [], 0
        self._search_gap, self._search_wait = 1, 0  # frames between failed global searches (doubling)
        self._gated = True  # the last frame was trusted or tracked without a search (or tracking starts)
        self._top_idx = np.nonzero(self.moving.normals[:, 2] > 0.5)[0]
        self._centroid, self._symmetries = _symmetries(scene.moving.polygon)

    # ---- helpers -------------------------------------------------------------------

    def _matcher(self, boxes):
        """A matcher whose disparity search covers the boxes (cached per range)."""
        rig = replace(self.rig, T_world_left=self.T_world_cam)
        key = disparity_range(rig, np.concatenate(boxes))
        if key not in self._matchers:
            self._matchers[key] = Matcher(StereoConfig(self.config.stereo_method, *key))
        return self._matchers[key]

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
        c, sc = self.config, self.scale
        planar, z, tilt = planar_from_matrix(T_world_part)
        ok = (
            fit.points >= c.min_points and fit.fitness >= c.min_fitness and fit.rmse <= sc.max_rmse(self.moving.spacing)
            and abs(z) <= sc.max_height and tilt <= math.radians(c.max_tilt_deg)
        )
        if not ok:
            return False, planar
        return self.see_through(T_world_part) <= c.max_see_through and self.coverage(T_world_part) >= c.min_coverage, planar

    def coverage(self, T_world_part):
        """Share of the model's top face (never hidden by the lower fixture) with scene points near it."""
        top = self._top_idx
        p = transform_points(T_world_part, self.moving.points[top])
        box = self._moving_box(planar_from_matrix(T_world_part)[0], 0.003)
        free = self._free
        inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
        if inbox.sum() < 10:
            return 0.0
        return evaluate_points(p, free[inbox], self.scale.max_corr)

    def see_through(self, T_world_part):
        """Share of the model's camera-facing points where the camera sees *behind* them.

        A measured surface farther than the model (by ``see_through_m``) means the part
        is not there: the strongest test against a pose that fits a subset of the
        points (a slid or turned fit). Occluders (hand, fixture) are nearer, not farther.
        """
        if self._disp_near is None:  # nearest surface within a pixel: silhouette rounding is no evidence
            d = np.where(np.isfinite(self._disp), self._disp, -1.0).astype(np.float32)
            self._disp_near = np.where(cv2.dilate(d, np.ones((3, 3), np.uint8)) > 0, cv2.dilate(d, np.ones((3, 3), np.uint8)), np.nan)
        disp = self._disp_near
        T = np.linalg.inv(self.T_world_cam) @ T_world_part
        idx = self.moving.visible(T)
        p = transform_points(T, self.moving.points[idx])
        z = p[:, 2]
        u = np.rint(self.rig.fx * p[:, 0] / z + self.rig.cx).astype(int)
        v = np.rint(self.rig.fy * p[:, 1] / z + self.rig.cy).astype(int)
        inside = (u >= 0) & (v >= 0) & (u < disp.shape[1]) & (v < disp.shape[0]) & (z > 0)
        d_meas = disp[v[inside], u[inside]]
        d_pred = self.rig.fx * self.rig.baseline / z[inside]
        valid = np.isfinite(d_meas)
        if valid.sum() < 20:
            return 1.0
        slack = d_pred[valid] * self.scale.see_through / z[inside][valid]
        return float(np.mean(d_meas[valid] < d_pred[valid] - slack))

    # ---- per frame -------------------------------------------------------------------

    def step(self, t, left, right):
        """Track one rectified stereo pair (mono8); returns a ``FrameResult``."""
        c = self.config
        res = FrameResult(float(t), self.moving.prism.name)
        pred = None if self.lost else self._predict()
        cpu0 = time.process_time()
        t0 = time.perf_counter()
        self._frame += 1
        if pred is None and self._search_wait > 0 and self._fixture_vis is not None:
            # lost, and the last global search is recent: nothing to match in this frame
            self._search_wait -= 1
            self._keep_fixed(res, lost=True)
            res.quality[res.moving] = Quality(0.0, float("nan"), 0, False, "none")
            res.T_world_cam = self.T_world_cam.copy()
            res.stage_ms = {"disparity": 0.0, "cloud": 0.0, "icp": 0.0, "global": 0.0}
            res.cpu_ms = 1e3 * (time.process_time() - cpu0)
            return res
        fixture_now = pred is not None and (self._fixture_vis is None or self._frame % c.fixture_every == 0)
        if pred is None:
            boxes = [self.work_box]
        elif fixture_now:
            boxes = [self._fixed_box(), self._moving_box(pred, c.moving_margin_m)]
        else:  # the fixture is static: between its updates only the moving part's window is matched
            boxes = [self._moving_box(pred, c.moving_margin_m)]
        disp = self._matcher(boxes).compute(left, right, *self._window(boxes))
        self._disp, self._disp_near = disp, None
        t1 = time.perf_counter()
        sc = self.base_scale
        cam_all, _ = backproject(self.rig, drop_discontinuities(disp, sc.jump_px))
        t2 = time.perf_counter()
        if not fixture_now and self._fixture_vis is not None:
            self._keep_fixed(res, lost=pred is None)
        if fixture_now or self._fixture_vis is None:
            first = self._fixture_vis is None
            for k in range(4 if first else 1):  # the first fit re-crops at its own result until it settles
                before = self.T_world_cam[:3, 3].copy()
                crops = self._fixed_crops(cam_all, pred)
                ok = self._track_fixed(crops, res, coarse=first and k == 0)
                if not ok or np.linalg.norm(self.T_world_cam[:3, 3] - before) < self.scale.footprint / 4:
                    break
            if ok:
                self._cam_evidence = (self._cam_evidence + [np.concatenate(crops)])[-c.camera_window:]
        t3 = time.perf_counter()
        world = transform_points(self.T_world_cam, cam_all)
        z = world[:, 2]
        sc = self.scale
        world = world[(z > sc.table_clear) & (z < self.height + sc.max_corr)]
        band = self.grid.lookup(self.fixed_band, world[:, :2]) & (world[:, 2] < self.scene.thickness + sc.fixed_clear)
        free = world[~band]
        self._free = free
        t2 += time.perf_counter() - t3  # cropping counts as cloud time
        fit, source, first_ok = None, "icp", False
        if pred is not None:
            box = self._moving_box(pred, c.moving_margin_m)
            inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
            crop = _subsample(free[inbox], c.max_moving_points, self.rng)
            T0 = pose_matrix(*pred)
            vis = self.moving.visible(np.linalg.inv(self.T_world_cam) @ T0)
            fit = icp(self.moving, crop, T0, sc.max_corr, c.icp_iterations, vis, TRACK_SCALES)
            ok, planar = self._gate(fit, fit.T)
            if not ok and self._gated:  # the part moved fast, or the start was rough: search around
                fit, planar, source = self._local_search(free, pred)
            elif not ok:  # the last frame needed a search too: a global search (backed off) instead
                fit, planar, source = None, None, "none"
            first_ok = ok
        t4 = time.perf_counter()
        if fit is None and self._search_wait > 0:  # a recent global search failed: wait before the next
            self._search_wait -= 1
        elif fit is None:
            fit, planar, source = self._reacquire(free)
            self._search_wait = self._search_gap  # the next global search waits (until a frame is trusted)
            self._search_gap = min(2 * self._search_gap, c.max_search_gap)  # back to 1 once a frame is trusted
        t5 = time.perf_counter()
        name = self.moving.prism.name
        determined, std = True, (float("nan"), float("nan"))
        if fit is not None and c.planar_refine:
            planar, determined, std = self._refine(free, planar)
        if fit is not None:
            res.estimate = planar
        if fit is not None and source == "global":
            # a re-acquisition is a hypothesis: tracked from in the next frame, never output itself
            res.quality[name] = Quality(fit.fitness, fit.rmse, fit.points, False, source, *std)
            self.prev, self.last, self.lost = None, self._unwrap(planar), False
            self._probation = c.probation_frames
        elif fit is not None and self._probation > 0:
            # the first frames tracked from a re-acquisition settle it (a box can slide along itself)
            self._probation -= 1
            res.quality[name] = Quality(fit.fitness, fit.rmse, fit.points, False, "settling", *std)
            self.prev, self.last, self.lost = None, self._unwrap(planar), False
        elif fit is not None and not determined:
            # the walls seen leave a direction free: the pose there is the start's, not the data's;
            # tracked on from, never output
            res.quality[name] = Quality(fit.fitness, fit.rmse, fit.points, False, "underdetermined", *std)
            self.prev, self.last, self.lost = self.last, self._unwrap(planar), False
        elif fit is not None:
            planar = self._unwrap(planar)
            res.planar = planar
            res.T_cam_part[name] = np.linalg.inv(self.T_world_cam) @ fit.T
            res.quality[name] = Quality(fit.fitness, fit.rmse, fit.points, True, source, *std)
            self.prev, self.last, self.lost = self.last, planar, False
        else:
            res.quality[name] = Quality(0.0, float("nan"), 0, False, "none")
            self.lost, self.prev = True, None
        self._gated = res.trusted or (pred is not None and first_ok)
        if res.trusted:
            self._search_gap, self._search_wait = 1, 0
        res.T_world_cam = self.T_world_cam.copy()
        res.cpu_ms = 1e3 * (time.process_time() - cpu0)
        res.stage_ms = {
            "disparity": 1e3 * (t1 - t0), "cloud": 1e3 * (t2 - t1), "icp": 1e3 * ((t3 - t2) + (t4 - t3)),
            "global": 1e3 * (t5 - t4),
        }
        return res

    def _fixed_crops(self, cam_all, pred):
        """Per fixed part, the points (camera frame) on its dilated footprint, off the moving part."""
        c = self.config
        world = transform_points(self.T_world_cam, cam_all)
        z = world[:, 2]
        low = (z > self.scale.table_clear) & (z < self.scene.thickness + self.scale.max_corr)
        cam_pts, world = cam_all[low], world[low]
        not_moving = None
        if pred is not None:
            pm = self.grid.mask(self.moving.prism.polygon @ _rot(pred[2]).T + pred[:2], 0.003)
            not_moving = ~self.grid.lookup(pm, world[:, :2])
        label = self.grid.lookup(self.fixed_labels, world[:, :2])
        if not_moving is not None:
            label = np.where(not_moving, label, 0)
        return [_subsample(cam_pts[label == k + 1], c.max_fixed_points, self.rng) for k in range(len(self.fixed))]

    def _refine(self, free, planar):
        """Planar (x, y, theta) from the wall points near the fitted pose (see ``planar``), and
        whether the walls determine it (False: a direction is free, see ``PlanarFit``)."""
        sc = self.scale
        box = self._moving_box(planar, 0.004)
        inbox = np.all((free[:, :2] >= box[0, :2]) & (free[:, :2] <= box[-1, :2]), axis=1)
        pts = free[inbox]
        z = pts[:, 2]
        corner = (z < sc.corner_clear) | (
            (z < self.scene.thickness + sc.corner_clear) & self.grid.lookup(self.corner_band, pts[:, :2])
        )
        out = refine_planar(self.moving.prism.polygon, self.height, _subsample(pts[~corner], 2500, self.rng), planar,
                            eye=self.T_world_cam[:3, 3], band=sc.wall_band, tukey=sc.tukey, top_clear=sc.top_clear)
        if out is None:  # too few wall points
            return planar, False, (float("inf"), float("inf"))
        std = (out.pos_std, out.theta_std)
        if not out.determined:  # a direction the walls leave free
            return planar, False, std
        q = out.pose
        if np.hypot(*(q[:2] - planar[:2])) > max(self.config.max_refine_shift_m, 4 * sc.sigma) or abs(_wrap(q[2] - planar[2])) > 0.03:
            return planar, False, std  # the walls and the 6-DoF fit disagree: neither is believed
        return q, True, std

    def _fixed_box(self):
        pts = np.concatenate([b.polygon for b in self.scene.fixed])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (0.0, self.scene.thickness)])

    def _track_fixed(self, crops, res, coarse=False):
        """Register the fixed parts jointly (one rigid fixture) on ``crops`` and the earlier
        evidence -> ``T_world_cam``; per-part quality; returns whether the fit passed."""
        c = self.config
        crop = np.concatenate(crops)
        T0 = np.linalg.inv(self.T_world_cam)  # fixture frame = world
        if self._fixture_vis is None:
            self._fixture_vis = self.fixture.visible(T0)
        scales = (4.0, 2.0, 1.0) if coarse else (1.0,)  # the fixture is static: one fine stage after the first fit
        sc = self.scale
        # all fixture evidence so far (the camera and the fixture are static): this frame's
        # crop first (its residuals give the per-part quality), then earlier ones, re-selected
        # at the current estimate (a crop taken at a poorer one may hold points off the fixture)
        older = np.zeros((0, 3))
        if self._cam_evidence:
            old = np.concatenate(self._cam_evidence)
            w = transform_points(self.T_world_cam, old)
            keep = (self.grid.lookup(self.fixed_labels, w[:, :2]) > 0) & (w[:, 2] > sc.table_clear)
            older = _subsample(old[keep], c.camera_points, self.rng)
        evidence = np.concatenate([crop, older])
        fit = icp(self.fixture, evidence, T0, sc.max_corr, c.icp_iterations, self._fixture_vis, scales) if len(crop) else None
        ok = (fit is not None and len(crop) >= c.min_points and fit.fitness >= c.min_fitness
              and fit.rmse <= sc.max_rmse(self.fixture.spacing))
        if ok:
            self.T_world_cam = np.linalg.inv(fit.T)
            self._measure_noise(crop)
        T_cam_world = np.linalg.inv(self.T_world_cam)
        start = 0
        for m, part in zip(self.fixed, crops, strict=True):  # per-part quality from the joint fit's inliers
            name = m.prism.name
            res.T_cam_part[name] = T_cam_world
            n = len(part)
            r = fit.residuals if fit is not None and fit.residuals is not None else np.zeros((0, 2))
            d = r[(r[:, 0] >= start) & (r[:, 0] < start + n), 1]
            start += n
            fitness = len(d) / n if n else 0.0
            rmse = float(np.sqrt(np.mean(d**2))) if len(d) else float("nan")
            res.quality[name] = self._fixed_quality[name] = Quality(fitness, rmse, n, ok and n > 0)
        return ok

    def _measure_noise(self, crop):
        """Noise of the frame: robust spread of the fixture's top-face heights (inside the
        footprints, away from their edges) at the current camera estimate -> ``self.scale``."""
        world = transform_points(self.T_world_cam, crop)
        dz = world[:, 2] - self.scene.thickness
        top = self.grid.lookup(self.fixed_inner, world[:, :2]) & (np.abs(dz) < self.base_scale.max_corr)
        if top.sum() >= 50:
            self._noise = (self._noise + [robust_sigma(dz[top])])[-self.config.camera_window:]
            self.scale = self.base_scale.with_noise(float(np.median(self._noise)))

    def _keep_fixed(self, res, lost):
        """Fixed parts at the last camera estimate: "held" between updates, untrusted while the
        moving part is lost (its points may lie on the fixture, so the fixture is not refitted)."""
        T_cam_world = np.linalg.inv(self.T_world_cam)
        for m in self.fixed:
            name = m.prism.name
            res.T_cam_part[name] = T_cam_world
            last = self._fixed_quality.get(name)
            if lost or last is None:
                res.quality[name] = Quality(0.0, float("nan"), 0, False, "none")
            else:
                res.quality[name] = Quality(last.fitness, last.rmse, last.points, last.trusted, "held")

    def _local_search(self, free, pred):
        """ICP from starts around the prediction (fast motion, a rough first pose): best gated fit."""
        best = (None, None, "none")
        for dx, dy, dth in LOCAL_STARTS:
            start = pred + (dx, dy, dth)
            fit = self._local_fit(free, pose_matrix(*start))
            if fit is None:
                continue
            ok, planar = self._gate(fit, fit.T)
            if ok and (best[0] is None or fit.fitness > best[0].fitness):
                best = (fit, planar, "icp")
        return best

    def _reacquire(self, free):
        """Global registration of the moving part in the working volume (the points off the fixture).

        FPFH + RANSAC locates the part; a box-like prism matches itself in several
        orientations, so each result also seeds upright hypotheses at its place: the
        yaw from the principal axis of the nearby points (4 quarter turns, for symmetric
        parts). Each is refined by ICP on the local crop and gated; the best fitness
        wins, ties broken by closeness to the last trusted pose.
        """
        c = self.config
        best = None
        poly = self.moving.prism.polygon
        centroid = poly.mean(axis=0)
        radius = 0.6 * float(np.hypot(*np.ptp(poly, axis=0)))
        body_axis = _principal_angle(self.moving.points[self.moving.normals[:, 2] > 0.5, :2])
        tried = []
        for k in range(c.global_attempts):
            T = global_register(self.moving, free, seed=c.seed + k, voxel=self.scale.voxel)
            if T is None:
                continue
            at = transform_points(T, np.array([[*centroid, self.height / 2]]))[0, :2]
            if any(np.hypot(*(at - p)) < 0.005 for p in tried):
                continue
            tried.append(at)
            near = free[(np.hypot(free[:, 0] - at[0], free[:, 1] - at[1]) < radius) & (free[:, 2] > self.scale.corner_clear)]
            starts = [T]
            if len(near) >= c.min_points:
                m = near[:, :2].mean(axis=0)
                phi = _principal_angle(near[:, :2]) - body_axis
                for q in range(4):
                    th = phi + q * math.pi / 2
                    starts.append(pose_matrix(*(m - _rot(th) @ centroid), th))
            for T0 in starts:
                fit = self._local_fit(free, T0)
                if fit is None:
                    continue
                ok, planar = self._gate(fit, fit.T)
                if not ok:
                    continue
                score = round(fit.fitness, 2)
                if self.last is not None:
                    score -= 0.1 * abs(_wrap(planar[2] - self.last[2])) + 2.0 * np.hypot(*(planar[:2] - self.last[:2]))
                if best is None or score > best[0]:
                    best = (score, fit, planar)
        if best is None:
            return None, None, "none"
        return best[1], self._nearest_equivalent(best[2]), "global"

    def _nearest_equivalent(self, planar):
        """Of the poses that place the part identically (its rotational symmetries about the
        centroid, e.g. a half turn for a rectangle), the one nearest the last estimate: a
        re-acquired symmetric part keeps its labelling (which end is which)."""
        if self.last is None:
            return planar
        best, cost = planar, abs(_wrap(planar[2] - self.last[2]))
        R = _rot(planar[2])
        for phi in self._symmetries:
            q = np.array([*(planar[:2] + R @ (self._centroid - _rot(phi) @ self._centroid)), planar[2] + phi])
            d = abs(_wrap(q[2] - self.last[2]))
            if d < cost:
                best, cost = q, d
        return best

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
            fit = icp(self.moving, _subsample(free[inbox], c.max_moving_points, self.rng), T0, self.scale.max_corr,
                      c.icp_iterations)
            T0 = fit.T
        return fit

    def _unwrap(self, planar):
        if self.last is not None:
            planar = planar.copy()
            planar[2] = self.last[2] + _wrap(planar[2] - self.last[2])
        return planar


def _symmetries(polygon, tol=1e-6):
    """(centroid (2,), rotation angles in (0, 2 pi) about it that map the polygon onto itself)."""
    poly = np.asarray(polygon, float)
    c = np.asarray(shapely.Polygon(poly).centroid.coords[0])
    out = []
    for phi in (math.pi / 2, math.pi, 3 * math.pi / 2, *(2 * math.pi * k / len(poly) for k in range(1, len(poly)))):
        moved = (poly - c) @ _rot(phi).T + c
        d = np.linalg.norm(moved[:, None, :] - poly[None, :, :], axis=2).min(axis=1)
        if d.max() < tol and not any(abs(_wrap(phi - p)) < 1e-9 for p in out):
            out.append(phi)
    return c, out


def _principal_angle(xy):
    """Direction [rad] of the principal axis of 2-D points (N, 2)."""
    d = xy - xy.mean(axis=0)
    w, v = np.linalg.eigh(d.T @ d)
    return math.atan2(v[1, -1], v[0, -1])


def _rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi
