"""Fixtures: small scenes with the geometry of cspace-math.md's test vectors."""

import numpy as np
import pytest
from cspace_scenes import L_SHAPE, LEFT, PEG, RIGHT, make_table


@pytest.fixture(scope="session")
def hole():
    """Note 2.1 hole: left block (v2 = b1, e1 = its wall), right block (v3 = b2, e3 = its wall, e2 top)."""
    return make_table(PEG, {"left": LEFT, "right": RIGHT})


@pytest.fixture(scope="session")
def chamfer():
    """The hole with a 45 degree chamfer on the left block: left/e2 from (-1.2, -0.5) to (-1.7, 0)."""
    left = [[-10, -5], [-1.2, -5], [-1.2, -0.5], [-1.7, 0], [-10, 0]]
    return make_table(PEG, {"left": left, "right": RIGHT})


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
