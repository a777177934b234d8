"""Small scenes with the geometry of cspace-math.md's test vectors (units are arbitrary there)."""

import numpy as np
import pytest

from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json

PEG = [[-1, -2], [1, -2], [1, 2], [-1, 2]]  # v0 BL, v1 BR, v2 TR, v3 TL; e3 = left side (cw vertex TL)
RIGHT = [[1.2, -5], [10, -5], [10, 0], [1.2, 0]]  # v3 = b2, e2 = top (cw (10, 0)), e3 = hole wall (cw b2)


def make_table(moving, fixed, name="test"):
    """FeatureTable of a scene with moving polygon ``moving`` and fixed polygons {name: polygon}."""
    data = {
        "name": name,
        "moving": {"name": "peg", "polygon": np.asarray(moving, dtype=float).tolist()},
        "fixed": [{"name": k, "polygon": np.asarray(v, dtype=float).tolist()} for k, v in fixed.items()],
    }
    return FeatureTable(scene_from_json(data))


@pytest.fixture(scope="session")
def hole():
    """Note 2.1 hole: left block (v2 = b1, e1 = its wall), right block (v3 = b2, e3 = its wall, e2 top)."""
    left = [[-10, -5], [-1.2, -5], [-1.2, 0], [-10, 0]]
    return make_table(PEG, {"left": left, "right": RIGHT})


@pytest.fixture(scope="session")
def chamfer():
    """The hole with a 45 degree chamfer on the left block: left/e2 from (-1.2, -0.5) to (-1.7, 0)."""
    left = [[-10, -5], [-1.2, -5], [-1.2, -0.5], [-1.7, 0], [-10, 0]]
    return make_table(PEG, {"left": left, "right": RIGHT})


L_SHAPE = np.array([[-1, -1], [10, -1], [10, 0], [0, 0], [0, 10], [-1, 10]], dtype=float)  # e2 floor, e3 wall


@pytest.fixture(scope="session")
def ladder():
    """T2: the floor edge (cw (10, 0), beta = pi) and the wall edge (cw (0, 0), beta = pi/2)."""
    return make_table(PEG, {"l": L_SHAPE})


@pytest.fixture(scope="session")
def ladder_rotated():
    """T2 invariance: the L-shape rotated by pi/6 and translated by (2, -1)."""
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    pts = L_SHAPE @ np.array([[c, s], [-s, c]]) + np.array([2.0, -1.0])
    return make_table(PEG, {"l": pts})
