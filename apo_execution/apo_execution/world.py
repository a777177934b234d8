"""The simulated world when it is not the demonstration's: fixtures moved, the part held turned.

A ``Displacement`` moves every fixed part of a scene by one rigid motion (dx, dy [m], a
rotation dtheta [rad] about the world origin) and turns the part in the gripper by
``grasp_rad`` (about the part's body origin). It exists only inside the simulator: the
executor plans, validates and monitors with the scene it was given. Success is judged
against the modeled goal moved by the same rigid motion (``apply``).
"""

import math
from dataclasses import dataclass, replace

import numpy as np

MAX_OFFSET_M = 0.002  # the bench's generator: offsets 0-2 mm,
MAX_ROTATION_RAD = math.radians(1.0)  # fixture rotations 0-1 deg,
MAX_GRASP_RAD = math.radians(1.0)  # the part turned in the gripper 0-1 deg


@dataclass(frozen=True)
class Displacement:
    """Rigid motion of the fixed parts (about the world origin) and the grasp's extra turn."""

    dx: float = 0.0
    dy: float = 0.0
    dtheta: float = 0.0
    grasp_rad: float = 0.0

    @property
    def offset_m(self):
        return math.hypot(self.dx, self.dy)

    @property
    def is_identity(self):
        return self.dx == self.dy == self.dtheta == self.grasp_rad == 0.0

    def points(self, xy):
        """World points (n, 2) moved by the fixtures' rigid motion."""
        c, s = math.cos(self.dtheta), math.sin(self.dtheta)
        return np.asarray(xy, float) @ np.array([[c, s], [-s, c]]) + (self.dx, self.dy)

    def apply(self, pose):
        """A part pose (3,) or poses (n, 3) moved with the fixtures (a pose relative to them kept)."""
        q = np.atleast_2d(np.asarray(pose, float))
        out = np.column_stack([self.points(q[:, :2]), q[:, 2] + self.dtheta])
        return out[0] if np.ndim(pose) == 1 else out

    def scene(self, scene):
        """The scene with every fixed part moved (the simulator's world)."""
        if self.dx == self.dy == self.dtheta == 0.0:
            return scene
        return replace(scene, fixed=tuple(replace(b, polygon=self.points(b.polygon)) for b in scene.fixed))

    def to_json(self):
        return {"dx_m": self.dx, "dy_m": self.dy, "dtheta_rad": self.dtheta, "grasp_rad": self.grasp_rad}


def random_displacement(rng, max_offset_m=MAX_OFFSET_M, max_rotation_rad=MAX_ROTATION_RAD,
                        max_grasp_rad=MAX_GRASP_RAD):
    """One displacement: offset uniform in [0, max] in a uniform direction, rotation and grasp
    turn uniform in [0, max] with a random sign (``rng``: numpy Generator)."""
    r = rng.uniform(0.0, max_offset_m)
    a = rng.uniform(0.0, 2 * math.pi)
    sign = rng.choice([-1.0, 1.0], size=2)
    return Displacement(r * math.cos(a), r * math.sin(a), float(sign[0] * rng.uniform(0.0, max_rotation_rad)),
                        float(sign[1] * rng.uniform(0.0, max_grasp_rad)))


def displacement_at(rng, offset_m, rotation_rad, grasp_rad):
    """A displacement of exactly these magnitudes with random direction and signs (bench cells)."""
    a = rng.uniform(0.0, 2 * math.pi)
    sign = rng.choice([-1.0, 1.0], size=2)
    return Displacement(offset_m * math.cos(a), offset_m * math.sin(a), float(sign[0] * rotation_rad),
                        float(sign[1] * grasp_rad))
