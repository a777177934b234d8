"""Part models and Open3D registration: point-to-plane ICP and FPFH + RANSAC.

ICP runs scene -> model: the scene crop is the *source* and the model (sampled from the
prism, exact normals) the *target*, so point-to-plane needs no scene normals and the
KD-tree built inside each call is the small model's. Global-registration thresholds
derive from the voxel size (Open3D pipeline convention; the tracker's voxel comes from
``rig.RigScale``).
"""

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from apo_perception.prisms import sample_surface

reg = o3d.pipelines.registration

VOXEL_M = 0.002  # default global registration voxel
FPFH_RADIUS, NORMAL_RADIUS, RANSAC_DIST = 5.0, 2.5, 1.5  # multiples of the voxel
RANSAC_ITERATIONS = 60000


def cloud(points, normals=None):
    """An Open3D point cloud from (N, 3) arrays."""
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    if normals is not None:
        pc.normals = o3d.utility.Vector3dVector(np.asarray(normals, np.float64))
    return pc


@dataclass
class PartModel:
    """Surface samples of one prism in its own frame (points, normals) and its FPFH model."""

    prism: object
    points: np.ndarray
    normals: np.ndarray
    _global: tuple = None
    spacing: float = None  # surface sample spacing [m]

    @classmethod
    def build(cls, prism, spacing=None):
        pts, nrm = sample_surface(prism) if spacing is None else sample_surface(prism, spacing)
        return cls(prism, pts, nrm, spacing=spacing)

    def visible(self, T_cam_part):
        """Indices of model points whose normal faces the camera at pose ``T_cam_part``."""
        R, t = T_cam_part[:3, :3], T_cam_part[:3, 3]
        p = self.points @ R.T + t
        n = self.normals @ R.T
        return np.nonzero(np.einsum("ij,ij->i", n, -p) > 0)[0]

    def global_model(self, voxel=VOXEL_M):
        """(downsampled cloud with normals, FPFH) for global registration, built once per voxel."""
        if self._global is None or self._global[0] != voxel:
            pc = cloud(self.points, self.normals).voxel_down_sample(voxel)
            fpfh = reg.compute_fpfh_feature(pc, o3d.geometry.KDTreeSearchParamHybrid(radius=FPFH_RADIUS * voxel, max_nn=100))
            self._global = (voxel, pc, fpfh)
        return self._global[1:]


@dataclass(frozen=True)
class Fit:
    """A registration result: ``T_ref_part`` (4, 4), fitness, inlier RMSE [m], source points."""

    T: np.ndarray
    fitness: float
    rmse: float
    points: int
    residuals: np.ndarray = None  # (K, 2): scene point index, inlier distance [m] (from ``icp``)


COARSE_TO_FINE = (4.0, 2.0, 1.0)  # correspondence distances, multiples of the final one


def icp(model, scene_pts, T_ref_part, max_corr, iterations, model_idx=None, scales=COARSE_TO_FINE):
    """Coarse-to-fine point-to-plane ICP of ``scene_pts`` (reference frame) onto the model.

    ``T_ref_part`` is the initial part pose; returns the refined one as a ``Fit``
    (fitness and RMSE at the final distance ``max_corr``). A robust Tukey kernel
    (width = the stage's distance) keeps clutter from dragging the fit.
    """
    idx = slice(None) if model_idx is None else model_idx
    target = cloud(model.points[idx], model.normals[idx])
    source = cloud(scene_pts)
    T = np.linalg.inv(T_ref_part)
    res = None
    for s in scales:
        d = max_corr * s
        res = reg.registration_icp(
            source, target, d, T,
            reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=d)),
            reg.ICPConvergenceCriteria(relative_fitness=1e-7, relative_rmse=1e-7, max_iteration=iterations),
        )
        T = np.asarray(res.transformation)
    pairs = np.asarray(res.correspondence_set)
    residuals = None
    if len(pairs):
        src = np.asarray(scene_pts, float)[pairs[:, 0]] @ T[:3, :3].T + T[:3, 3]
        tgt = model.points[idx][pairs[:, 1]]
        residuals = np.column_stack([pairs[:, 0], np.linalg.norm(src - tgt, axis=1)])
    return Fit(np.linalg.inv(T), float(res.fitness), float(res.inlier_rmse), len(scene_pts), residuals)


def global_register(model, scene_pts, seed=0, voxel=VOXEL_M):
    """FPFH + RANSAC pose ``T_ref_part`` of the model in a scene crop (reference frame), or None."""
    if len(scene_pts) < 30:
        return None
    o3d.utility.random.seed(int(seed))
    pc = cloud(scene_pts).voxel_down_sample(voxel)
    if len(pc.points) < 30:
        return None
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=NORMAL_RADIUS * voxel, max_nn=30))
    fpfh = reg.compute_fpfh_feature(pc, o3d.geometry.KDTreeSearchParamHybrid(radius=FPFH_RADIUS * voxel, max_nn=100))
    mpc, mfpfh = model.global_model(voxel)
    dist = RANSAC_DIST * voxel
    res = reg.registration_ransac_based_on_feature_matching(
        pc, mpc, fpfh, mfpfh, True, dist,
        reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(dist)],
        reg.RANSACConvergenceCriteria(RANSAC_ITERATIONS, 0.999),
    )
    if res.fitness <= 0:
        return None
    return np.linalg.inv(np.asarray(res.transformation))


def evaluate(model, scene_pts, T_ref_part, max_corr):
    """(fitness, inlier RMSE) of scene points against the model at a given pose."""
    if len(scene_pts) == 0:
        return 0.0, float("nan")
    res = reg.evaluate_registration(cloud(scene_pts), cloud(model.points), max_corr, np.linalg.inv(T_ref_part))
    return float(res.fitness), float(res.inlier_rmse)


def evaluate_points(points, scene_pts, max_corr):
    """Share of ``points`` with a scene point within ``max_corr`` [m]."""
    res = reg.evaluate_registration(cloud(points), cloud(scene_pts), max_corr, np.eye(4))
    return float(res.fitness)


def fixture_model(fixed_models, seam_m=0.0005):
    """One rigid model of all fixed parts (world frame), without wall samples on seams.

    A wall sample whose point just outside it lies inside another fixed part is hidden
    (the parts touch there) and would attract the neighbour's points.
    """
    import shapely

    polys = [shapely.Polygon(m.prism.polygon) for m in fixed_models]
    pts, nrm = [], []
    for k, m in enumerate(fixed_models):
        probe = m.points[:, :2] + seam_m * m.normals[:, :2]
        hidden = np.zeros(len(m.points), bool)
        wall = np.abs(m.normals[:, 2]) < 0.5
        for j, poly in enumerate(polys):
            if j != k:
                hidden |= wall & shapely.contains_xy(poly.buffer(1e-6), probe[:, 0], probe[:, 1])
        pts.append(m.points[~hidden])
        nrm.append(m.normals[~hidden])
    return PartModel(None, np.concatenate(pts), np.concatenate(nrm), spacing=fixed_models[0].spacing)
