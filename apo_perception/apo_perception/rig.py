"""Tracker thresholds from the calibrated rig and the measured noise of the frame.

Two lengths set every threshold, so the same tracker works from 0.25 m to 1 m, for
baselines of 4-15 cm and focal lengths of 400-1400 px:

- the pixel footprint at the working distance Z (the depth of the working area's centre
  in the left camera): ``footprint = Z / f`` [m/px];
- the point noise ``sigma`` [m]: first the rig's prediction, the depth step per pixel of
  disparity times the matcher's sub-pixel disparity noise,
  ``sigma = Z**2 / (f * B) * DISPARITY_NOISE_PX``, then (``with_noise``) the noise
  measured in the frames: the robust spread (1.4826 x MAD) of the fixture's top-face
  heights, kept within [1/2, 2] x the prediction.

From them (multiples are dimensionless, chosen on the tuning rigs of ``sweep``):

- table cut: points below ``3 sigma`` belong to the table; the fixture's surface band
  (excluded from the moving part's crop) is ``thickness + 3 sigma``;
- ICP: final correspondence distance ``5 sigma``, at least ``2 footprint``; fit gates:
  ``|z| <= 4 sigma``, inlier RMSE ``<= 1.5 sqrt(sigma**2 + s**2 / 6)`` (``s`` = model
  sample spacing: the mean squared distance of a plane point to its nearest grid sample
  is ``s**2 / 6``);
- model sample spacing ``3 footprint`` in [1, 3] mm; crop grid cell ``footprint`` in
  [0.3, 1] mm; global-registration voxel ``max(2 mm, 4 footprint)``;
- planar refinement: wall band ``4 sigma``, Tukey width ``2.5 sigma``, top-face clearance
  ``3 sigma``; concave-corner clearance ``6 sigma``; see-through slack ``6 sigma``;
- disparity jumps: half the fixture thickness in disparity, ``0.5 thickness f B / Z**2``,
  in [1, 3] px (a smaller jump than the fixture's edge would pass unnoticed).
"""

import math
from dataclasses import dataclass, replace

import numpy as np

DISPARITY_NOISE_PX = 0.2  # sub-pixel disparity noise of 3-way SGBM on the parts' textures
MEASURED_RANGE = (0.5, 2.0)  # measured noise is kept within this factor of the prediction


@dataclass(frozen=True)
class RigScale:
    """The two lengths (see the module docstring) and the thresholds derived from them [m]."""

    distance: float  # working distance Z
    footprint: float  # Z / f
    depth_step: float  # Z^2 / (f B): depth per pixel of disparity
    predicted: float  # depth_step * DISPARITY_NOISE_PX
    sigma: float  # the noise in use (predicted, or measured)
    thickness: float

    @property
    def table_clear(self):
        return 3.0 * self.sigma

    @property
    def fixed_clear(self):
        return 3.0 * self.sigma

    @property
    def max_corr(self):
        return max(5.0 * self.sigma, 2.0 * self.footprint)

    @property
    def max_height(self):
        return 4.0 * self.sigma

    @property
    def model_spacing(self):
        return float(np.clip(3.0 * self.footprint, 0.001, 0.003))

    def max_rmse(self, spacing):
        return 1.5 * math.sqrt(self.sigma**2 + spacing**2 / 6.0)

    @property
    def grid_cell(self):
        return float(np.clip(self.footprint, 0.0003, 0.001))

    @property
    def voxel(self):
        return max(0.002, 4.0 * self.footprint)

    @property
    def wall_band(self):
        return 4.0 * self.sigma

    @property
    def tukey(self):
        return 2.5 * self.sigma

    @property
    def top_clear(self):
        return 3.0 * self.sigma

    @property
    def corner_clear(self):
        return 6.0 * self.sigma

    @property
    def see_through(self):
        return 6.0 * self.sigma

    @property
    def jump_px(self):
        return float(np.clip(0.5 * self.thickness / self.depth_step, 1.0, 3.0))

    def with_noise(self, measured):
        """The same rig with the noise measured in a frame (clamped to ``MEASURED_RANGE``)."""
        lo, hi = MEASURED_RANGE
        return replace(self, sigma=float(np.clip(measured, lo * self.predicted, hi * self.predicted)))


def rig_scale(rig, centre_world, thickness):
    """``RigScale`` of a rig (fx, baseline, ``T_world_left``) at a world point (3,) [m]."""
    cam = np.linalg.inv(rig.T_world_left) @ np.append(np.asarray(centre_world, float), 1.0)
    z = float(cam[2])
    if not z > 0:
        raise ValueError("the working area is behind the camera")
    step = z * z / (rig.fx * rig.baseline)
    sigma = step * DISPARITY_NOISE_PX
    return RigScale(z, z / rig.fx, step, sigma, sigma, float(thickness))


def robust_sigma(values):
    """1.4826 x the median absolute deviation (a Gaussian's sigma, robust to outliers)."""
    v = np.asarray(values, float)
    return 1.4826 * float(np.median(np.abs(v - np.median(v))))
