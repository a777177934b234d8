"""The calibrated stereo pair: pinhole intrinsics, baseline, left camera pose in the world.

Optical frames (REP-103): z forward, x right, y down. The right camera is the left one
moved by ``baseline`` along its x axis (parallel axes, already rectified). Pixel (u, v)
is the centre of column u, row v, so the principal point of a centred frustum is
((W - 1) / 2, (H - 1) / 2).
"""

from dataclasses import dataclass, replace

import numpy as np

DEFAULT_SIZE = (640, 480)
DEFAULT_FX_FRACTION = 1.0  # fx = fraction * width (about 35 deg half field of view)
DEFAULT_BASELINE_M = 0.05
DEFAULT_ELEVATION_DEG = 42.0  # viewing direction above the plane
DEFAULT_AZIMUTH_DEG = 50.0  # camera seen from the scene centre, from +x towards +y
DEFAULT_DISTANCE_M = 0.30


@dataclass(frozen=True)
class StereoRig:
    """Intrinsics (pixels), baseline [m] and ``T_world_left`` (4, 4) of the left optical frame."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    baseline: float
    T_world_left: np.ndarray

    @property
    def K(self):
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    @property
    def T_world_right(self):
        shift = np.eye(4)
        shift[0, 3] = self.baseline
        return self.T_world_left @ shift

    def scaled(self, factor):
        """The same rig at ``factor`` x the resolution (pixel centres kept consistent)."""
        w, h = int(round(self.width * factor)), int(round(self.height * factor))
        return replace(
            self,
            width=w,
            height=h,
            fx=self.fx * factor,
            fy=self.fy * factor,
            cx=(self.cx + 0.5) * factor - 0.5,
            cy=(self.cy + 0.5) * factor - 0.5,
        )


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """Pose (4, 4) of an optical frame at ``eye`` looking at ``target`` (image up ~ ``up``)."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


def rig_for_scene(scene, poses=None, size=DEFAULT_SIZE, baseline=DEFAULT_BASELINE_M,
                  elevation_deg=DEFAULT_ELEVATION_DEG, azimuth_deg=DEFAULT_AZIMUTH_DEG, distance=None, fx=None):
    """A rig aimed at the fixed parts and the moving part's swept area, from above and to the side.

    ``poses`` (N, 3) are the moving part's poses (for framing); the distance grows with
    the extent of the working area (at least ``DEFAULT_DISTANCE_M``) unless ``distance`` [m]
    is given; ``fx`` [px] defaults to ``DEFAULT_FX_FRACTION`` x the width.
    """
    pts = [b.polygon for b in scene.fixed]
    if poses is not None:
        for q in np.asarray(poses, float)[:: max(1, len(poses) // 16)]:
            c, s = np.cos(q[2]), np.sin(q[2])
            pts.append(scene.moving.polygon @ np.array([[c, s], [-s, c]]) + q[:2])
    pts = np.concatenate(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = np.array([*(lo + hi) / 2, 0.0])
    if distance is None:
        distance = max(DEFAULT_DISTANCE_M, 1.3 * float(np.ptp(pts, axis=0).max()))
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    T = look_at(centre + distance * d, centre)
    w, h = size
    f = DEFAULT_FX_FRACTION * w if fx is None else float(fx)
    return StereoRig(w, h, f, f, (w - 1) / 2, (h - 1) / 2, baseline, T)


def camera_info_fields(rig, right=False):
    """K, D, R, P (row-major lists) of a rectified sensor_msgs/CameraInfo for one camera."""
    K = rig.K
    P = np.zeros((3, 4))
    P[:, :3] = K
    if right:
        P[0, 3] = -rig.fx * rig.baseline
    return {
        "width": rig.width,
        "height": rig.height,
        "distortion_model": "plumb_bob",
        "d": [0.0] * 5,
        "k": K.ravel().tolist(),
        "r": np.eye(3).ravel().tolist(),
        "p": P.ravel().tolist(),
    }


def rig_from_camera_info(left, right, T_world_left):
    """Rebuild a rig from the two CameraInfo field dicts (as ``camera_info_fields``)."""
    P1 = np.asarray(left["p"], float).reshape(3, 4)
    P2 = np.asarray(right["p"], float).reshape(3, 4)
    baseline = -P2[0, 3] / P2[0, 0]
    return StereoRig(
        int(left["width"]), int(left["height"]), P1[0, 0], P1[1, 1], P1[0, 2], P1[1, 2], float(baseline),
        np.asarray(T_world_left, float),
    )


def transform_points(T, pts):
    """Apply a 4x4 transform to points (N, 3)."""
    return pts @ T[:3, :3].T + T[:3, 3]


def pose_matrix(x, y, theta, z=0.0):
    """4x4 of a planar pose (rotation theta about world z)."""
    c, s = np.cos(theta), np.sin(theta)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [x, y, z]
    return T
