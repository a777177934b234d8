"""Planar refinement: the moving part's (x, y, theta) from its side-wall points.

The part lies on the assembly plane, so its pose there has three degrees of freedom.
After the 6-DoF ICP, the scene points on the prism's side walls (world frame, the plane
from the fixed parts) are fitted to the exact walls (polygon edges, not samples) by a
robust Gauss-Newton in (x, y, theta): a small tilt of the 6-DoF fit no longer leaks
into the planar pose. Top-face points carry no planar information and are not used.

Whether the walls determine the pose is judged by the fit's covariance,
``rmse**2 * CORRELATED_POINTS * H**-1`` (``H`` the robust Gauss-Newton matrix; stereo
points within a matching window share their error, so ``CORRELATED_POINTS`` of them count
as one): the pose is determined when its standard deviation is at most ``MAX_POS_STD_M``
in every direction of the plane and ``MAX_THETA_STD_RAD`` in theta. One wall seen, or a
few points on the second, leaves a direction free (the aperture problem).
"""

from typing import NamedTuple

import numpy as np

WALL_BAND_M = 0.002  # a point within this of a wall (and beside it) is a wall point
TUKEY_M = 0.0012
TOP_CLEAR_M = 0.0015  # points closer than this to the top face are top-face points
MIN_WALL_POINTS = 60
# walls seen closer than 10 deg to edge-on span a few pixels, all within the matcher's window of
# their edges (fattened or rounded there): their points say nothing about where the wall is
MIN_COS_INCIDENCE = np.cos(np.radians(80.0))
MAX_CONDITION = 1e8  # of the Gauss-Newton matrix: above it a direction is left free (a single wall)
CORRELATED_POINTS = 10.0
MAX_POS_STD_M = 0.00025
MAX_THETA_STD_RAD = np.radians(0.15)


class PlanarFit(NamedTuple):
    """Result of ``refine_planar``.

    ``determined`` is False when the wall points leave a direction of (x, y, theta)
    free (the aperture problem: one wall seen, the others hidden or facing away); the
    pose is then the last iterate, undetermined along that direction.
    """

    pose: np.ndarray  # (3,) x [m], y [m], theta [rad]
    used: int  # wall points within the robust kernel
    rmse: float  # their residual RMSE [m]
    determined: bool
    pos_std: float = float("inf")  # largest standard deviation of (x, y) [m]
    theta_std: float = float("inf")  # [rad]


def _rot(th):
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def wall_residuals(polygon, pts, pose, band=WALL_BAND_M, eye=None):
    """Signed distances (K,) of wall points to their nearest wall, and the Jacobian (K, 3).

    With the camera position ``eye`` (3,) [m], walls seen at a grazing angle are skipped.
    """
    a = np.asarray(polygon, float)
    b = np.roll(a, -1, axis=0)
    d = b - a
    length = np.linalg.norm(d, axis=1)
    d = d / length[:, None]
    n = np.stack([d[:, 1], -d[:, 0]], axis=1)  # outward for CCW
    R = _rot(pose[2])
    body = (pts[:, :2] - pose[:2]) @ R  # R^T (p - t)
    rel = body[:, None, :] - a[None, :, :]
    s = np.einsum("kij,ij->ki", rel, n)
    u = np.einsum("kij,ij->ki", rel, d)
    ok = (np.abs(s) < band) & (u > band) & (u < length - band)  # corners are ambiguous
    if eye is not None:
        view = eye[None, :] - pts
        view /= np.linalg.norm(view, axis=1, keepdims=True)
        cos_inc = view[:, :2] @ (n @ R.T).T  # (K, walls): the walls are vertical
        ok &= cos_inc > MIN_COS_INCIDENCE
    s_masked = np.where(ok, np.abs(s), np.inf)
    i = np.argmin(s_masked, axis=1)
    use = np.isfinite(s_masked[np.arange(len(pts)), i])
    i, k = i[use], np.nonzero(use)[0]
    r = s[k, i]
    Nw = n[i] @ R.T  # world normals
    perp = np.stack([-n[i, 1], n[i, 0]], axis=1) @ R.T
    J = np.column_stack([-Nw, np.einsum("kj,kj->k", perp, pts[k, :2] - pose[:2])])
    return r, J


def refine_planar(polygon, height, pts, pose, iterations=8, eye=None, band=WALL_BAND_M, tukey=TUKEY_M,
                  top_clear=TOP_CLEAR_M):
    """Robust Gauss-Newton (x, y, theta) from wall points (N, 3) in the world, from ``pose``.

    ``eye`` (3,): the camera position [m] in the world; walls it sees near edge-on are skipped.
    ``band``, ``tukey``, ``top_clear`` [m]: wall band, robust kernel width and top-face
    clearance (defaults for the bundled rig; the tracker passes ``rig.RigScale``'s).

    Returns a ``PlanarFit``, or None if fewer than ``MIN_WALL_POINTS`` wall points.
    """
    z = pts[:, 2]
    pts = pts[(z > 0.0005) & (z < height - top_clear)]
    q = np.asarray(pose, float).copy()
    r = np.zeros(0)
    determined = True
    for _ in range(iterations):
        r, J = wall_residuals(polygon, pts, q, band=band, eye=eye)
        if len(r) < MIN_WALL_POINTS:
            return None
        w = np.where(np.abs(r) < tukey, (1 - (r / tukey) ** 2) ** 2, 0.0)
        H = J.T @ (J * w[:, None]) + np.diag([1e-9, 1e-9, 1e-12])
        if np.linalg.cond(H) > MAX_CONDITION:
            determined = False
            break
        step = -np.linalg.solve(H, J.T @ (w * r))
        q += step
        if np.hypot(step[0], step[1]) < 1e-7 and abs(step[2]) < 1e-6:
            break
    r, J = wall_residuals(polygon, pts, q, band=band, eye=eye)
    if len(r) < MIN_WALL_POINTS:
        return None
    inl = np.abs(r) < tukey
    rmse = float(np.sqrt(np.mean(r[inl] ** 2))) if inl.any() else float("nan")
    w = np.where(inl, (1 - (r / tukey) ** 2) ** 2, 0.0)
    H = J.T @ (J * w[:, None])
    pos_std = theta_std = float("inf")
    if determined and np.isfinite(rmse) and np.linalg.cond(H + np.diag([1e-9, 1e-9, 1e-12])) <= MAX_CONDITION:
        cov = rmse**2 * CORRELATED_POINTS * np.linalg.inv(H + np.diag([1e-9, 1e-9, 1e-12]))
        pos_std = float(np.sqrt(max(np.linalg.eigvalsh(cov[:2, :2]).max(), 0.0)))
        theta_std = float(np.sqrt(max(cov[2, 2], 0.0)))
    determined = pos_std <= MAX_POS_STD_M and theta_std <= MAX_THETA_STD_RAD
    return PlanarFit(q, int(inl.sum()), rmse, determined, pos_std, theta_std)
