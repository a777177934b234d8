"""Shared scenes for the contact tests: the formats.md peg-in-hole and small variants."""

import copy

import pytest

from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json

PEG_IN_HOLE = {
    "name": "peg-in-hole",
    "moving": {"name": "peg", "polygon": [[-0.01, 0.0], [0.01, 0.0], [0.01, 0.06], [-0.01, 0.06]]},
    "fixed": [
        {"name": "left", "polygon": [[-0.10, -0.05], [-0.0105, -0.05], [-0.0105, 0.0], [-0.10, 0.0]]},
        {"name": "right", "polygon": [[0.0105, -0.05], [0.10, -0.05], [0.10, 0.0], [0.0105, 0.0]]},
        {"name": "floor", "polygon": [[-0.10, -0.08], [0.10, -0.08], [0.10, -0.05], [-0.10, -0.05]]},
    ],
    "tolerances": {"ve": 0.001, "vv": 0.001, "ee_angle": 0.02, "ee_offset": 0.001},
}

# One non-convex fixed part: a U-shaped slot (inner gap 21 mm, 50 mm deep).
U_SLOT = {
    "name": "u-slot",
    "moving": copy.deepcopy(PEG_IN_HOLE["moving"]),
    "fixed": [
        {
            "name": "slot",
            "polygon": [
                [-0.10, -0.08], [0.10, -0.08], [0.10, 0.0], [0.0105, 0.0],
                [0.0105, -0.05], [-0.0105, -0.05], [-0.0105, 0.0], [-0.10, 0.0],
            ],
        }
    ],
}

# A non-convex moving part (an L; v3 = (0, 0.02) is reflex) in the formats.md hole.
L_PEG = copy.deepcopy(PEG_IN_HOLE)
L_PEG["name"] = "l-peg"
L_PEG["moving"] = {
    "name": "peg",
    "polygon": [[-0.01, 0.0], [0.01, 0.0], [0.01, 0.02], [0.0, 0.02], [0.0, 0.06], [-0.01, 0.06]],
}


def make_table(data, **changes):
    data = copy.deepcopy(data)
    data.update(changes)
    return FeatureTable(scene_from_json(data))


@pytest.fixture(scope="session")
def hole():
    return make_table(PEG_IN_HOLE)


@pytest.fixture(scope="session")
def uslot():
    return make_table(U_SLOT)
