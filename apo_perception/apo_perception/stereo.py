"""Rectified stereo -> disparity (OpenCV StereoBM or StereoSGBM 3-way) -> 3-D points.

Only the image rows that the region of interest covers are matched (the cost is per
row); the disparity search range comes from the depth range of the working volume.
"""

from dataclasses import dataclass

import cv2
import numpy as np

from apo_perception.camera import transform_points

BLOCK_SIZE = 7  # StereoBM
# SGBM's window: a fronto-parallel window on a steeply slanted wall (the parts' side walls,
# seen at 50-60 deg) biases the wall's disparity slope; at 7 px this turned a 40 mm wall by
# up to 0.7 deg, at 5 px by at most 0.4 deg (the smoothness terms keep 5 px from getting noisy)
SGBM_BLOCK_SIZE = 5
UNIQUENESS = 12
SPECKLE_WINDOW, SPECKLE_RANGE = 80, 2
SGBM_MIN_TEXTURE = 8.0  # mean |d/dx| (grey levels per pixel, 3x3 Sobel) below which SGBM output is dropped


@dataclass(frozen=True)
class StereoConfig:
    """Matcher choice ('bm' or 'sgbm') and its disparity search range [px]."""

    method: str = "bm"
    min_disparity: int = 0
    num_disparities: int = 64
    block_size: int = None  # None: BLOCK_SIZE for BM, SGBM_BLOCK_SIZE for SGBM

    def __post_init__(self):
        if self.block_size is None:
            object.__setattr__(self, "block_size", SGBM_BLOCK_SIZE if self.method == "sgbm" else BLOCK_SIZE)


def disparity_range(rig, world_box):
    """(min, count) of a disparity search covering world points ``world_box`` (N, 3)."""
    cam = transform_points(np.linalg.inv(rig.T_world_left), world_box)
    z = cam[:, 2]
    dmax = rig.fx * rig.baseline / z.min()
    dmin = rig.fx * rig.baseline / z.max()
    lo = max(0, int(np.floor(dmin / 16.0)) * 16 - 16)
    count = int(np.ceil((dmax - lo) / 16.0)) * 16 + 16
    return lo, count


class Matcher:
    """A configured OpenCV stereo matcher; ``compute`` returns disparity [px] (NaN = invalid)."""

    def __init__(self, config):
        self.config = c = config
        if c.method == "bm":
            m = cv2.StereoBM_create(c.num_disparities, c.block_size)
            m.setMinDisparity(c.min_disparity)
            m.setUniquenessRatio(UNIQUENESS)
            m.setTextureThreshold(10)
            m.setPreFilterCap(31)
        elif c.method == "sgbm":
            b = c.block_size
            m = cv2.StereoSGBM_create(
                minDisparity=c.min_disparity, numDisparities=c.num_disparities, blockSize=b,
                P1=8 * b * b, P2=32 * b * b, disp12MaxDiff=1, preFilterCap=63,
                uniquenessRatio=UNIQUENESS, mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
            )
        else:
            raise ValueError(f"unknown stereo method {c.method!r} (bm or sgbm)")
        m.setSpeckleWindowSize(SPECKLE_WINDOW)
        m.setSpeckleRange(SPECKLE_RANGE)
        self.matcher = m

    def compute(self, left, right, rows=None, cols=None):
        """Disparity (H, W) float32 of rectified mono8 images (NaN = invalid).

        Only the window ``rows`` = (r0, r1), ``cols`` = (c0, c1) of the left image is
        matched; columns left of it are included as far as the search range needs.
        """
        h, w = left.shape
        c = self.config
        r0, r1 = rows if rows is not None else (0, h)
        c0, c1 = cols if cols is not None else (0, w)
        pad = c.block_size // 2 + 1
        a, b = max(0, r0 - pad), min(h, r1 + pad)
        need = c0 - c.min_disparity - c.num_disparities - pad  # first column the search needs
        ca, cb = max(0, need), min(w, c1 + pad)
        L, R = left[a:b, ca:cb], right[a:b, ca:cb]
        extra = max(0, -need)  # OpenCV leaves the first min+num columns empty: pad instead of losing them
        if extra:
            L = cv2.copyMakeBorder(L, 0, 0, extra, 0, cv2.BORDER_REPLICATE)
            R = cv2.copyMakeBorder(R, 0, 0, extra, 0, cv2.BORDER_REPLICATE)
        raw = self.matcher.compute(np.ascontiguousarray(L), np.ascontiguousarray(R))[:, extra:]
        disp = np.full(left.shape, np.nan, np.float32)
        part = raw.astype(np.float32) / 16.0
        part[raw <= (c.min_disparity - 1) * 16] = np.nan
        if c.method == "sgbm":  # SGBM fills textureless areas by smoothness: drop them as BM does
            gx = np.abs(cv2.Sobel(left[a:b, ca:cb], cv2.CV_32F, 1, 0, ksize=3))
            part[cv2.boxFilter(gx, -1, (c.block_size, c.block_size)) < SGBM_MIN_TEXTURE] = np.nan
        disp[r0:r1, ca:cb] = part[r0 - a : r1 - a]
        return disp


def drop_discontinuities(disp, jump_px=3.0, radius=2):
    """NaN out pixels within ``radius`` of a disparity jump > ``jump_px`` (block-matching
    fattens foreground surfaces by half a window there)."""
    k = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    valid = np.isfinite(disp)
    hi = cv2.dilate(np.where(valid, disp, 0.0).astype(np.float32), k)
    lo = cv2.erode(np.where(valid, disp, 1e4).astype(np.float32), k)
    out = disp.copy()
    out[valid & (hi - lo > jump_px)] = np.nan
    return out


def backproject(rig, disp, mask=None):
    """Points (N, 3) in the left optical frame from disparity, with their pixels (N, 2)."""
    valid = np.isfinite(disp) & (disp > 0)
    if mask is not None:
        valid &= mask
    v, u = np.nonzero(valid)
    d = disp[v, u]
    z = rig.fx * rig.baseline / d
    x = (u - rig.cx) * z / rig.fx
    y = (v - rig.cy) * z / rig.fy
    return np.column_stack([x, y, z]), np.column_stack([u, v])


def rectify_maps(K, D, R, P, size):
    """cv2 remap tables for one camera, or None when the image is already rectified."""
    K, R = np.asarray(K, float).reshape(3, 3), np.asarray(R, float).reshape(3, 3)
    D, P = np.asarray(D, float).ravel(), np.asarray(P, float).reshape(3, 4)
    if np.allclose(D, 0) and np.allclose(R, np.eye(3)) and np.allclose(K, P[:, :3]):
        return None
    return cv2.initUndistortRectifyMap(K, D, R, P, size, cv2.CV_16SC2)


def rectify(image, maps):
    """Apply ``rectify_maps`` (identity when None)."""
    return image if maps is None else cv2.remap(image, maps[0], maps[1], cv2.INTER_LINEAR)
