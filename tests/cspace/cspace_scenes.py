"""Scene builders for the c-space tests (geometry of cspace-math.md 2.1; units are arbitrary there)."""

import numpy as np

from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json

PEG = [[-1, -2], [1, -2], [1, 2], [-1, 2]]  # v0 BL, v1 BR, v2 TR, v3 TL; e3 = left side (cw vertex TL)
RIGHT = [[1.2, -5], [10, -5], [10, 0], [1.2, 0]]  # v3 = b2, e2 = top (cw (10, 0)), e3 = hole wall (cw b2)
LEFT = [[-10, -5], [-1.2, -5], [-1.2, 0], [-10, 0]]  # v2 = b1, e1 = hole wall (cw (-1.2, -5))
L_SHAPE = np.array([[-1, -1], [10, -1], [10, 0], [0, 0], [0, 10], [-1, 10]], dtype=float)  # e2 floor, e3 wall


def make_table(moving, fixed, name="test"):
    """FeatureTable of a scene with moving polygon ``moving`` and fixed polygons {name: polygon}."""
    data = {
        "name": name,
        "moving": {"name": "peg", "polygon": np.asarray(moving, dtype=float).tolist()},
        "fixed": [{"name": k, "polygon": np.asarray(v, dtype=float).tolist()} for k, v in fixed.items()],
    }
    return FeatureTable(scene_from_json(data))
