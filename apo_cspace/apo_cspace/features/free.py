"""Free space: the empty contact set, dimension 3, parameters = the pose itself."""

import numpy as np

from apo_cspace.features.base import Feature, as_poses


class FreeSpace(Feature):
    """No contact: params, point and project are the identity; validity is +inf."""

    kind = "free"
    dimension = 3
    param_names = ("x", "y", "theta")

    def __init__(self, table):
        super().__init__(table, frozenset(), ())

    def params(self, q):
        return as_poses(q).copy()

    def point(self, u):
        return as_poses(u).copy()

    def residual(self, q):
        return np.zeros((len(as_poses(q)), 0))
