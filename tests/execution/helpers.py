"""Small scenes and hand-made paths for the execution tests."""

import json

import numpy as np

from apo_contacts.scene import scene_from_json
from apo_cspace.synth import builtin_scene_path

with open(builtin_scene_path("peg-in-hole"), encoding="utf-8") as _f:
    PEG_IN_HOLE = json.load(_f)  # the bundled scene, formats.md's example


def scene(half_gap=0.0105, depth=0.02):
    """Peg-in-hole with the hole walls at +-half_gap and a shallow hole (short tests)."""
    d = {**PEG_IN_HOLE, "fixed": [
        {"name": "left", "polygon": [[-0.10, -depth], [-half_gap, -depth], [-half_gap, 0.0], [-0.10, 0.0]]},
        {"name": "right", "polygon": [[half_gap, -depth], [0.10, -depth], [0.10, 0.0], [half_gap, 0.0]]},
        {"name": "floor", "polygon": [[-0.10, -depth - 0.03], [0.10, -depth - 0.03], [0.10, -depth], [-0.10, -depth]]},
    ]}
    return scene_from_json(d)


def insertion_model(depth=0.02, x=0.0, start_y=0.01, n=60, speed=0.02):
    """Model JSON of a straight-down insertion from start_y to the hole floor (two segments)."""
    ys = np.linspace(start_y, -depth, n)
    t = (start_y - ys) / speed
    path = [[float(tt), x, float(y), 0.0] for tt, y in zip(t, ys, strict=True)]
    goal = [x, -depth, 0.0]
    k = n - 1
    return {
        "scene": "peg-in-hole",
        "observations": [{"t": float(tt), "segment": 0 if i < k else 1, "corrected": p[1:]}
                         for i, (tt, p) in enumerate(zip(t, path, strict=True))],
        "segments": [
            {"contacts": [], "dimension": 3, "feature": "free", "observations": [0, k - 1],
             "start": path[0][1:], "end": goal},
            {"contacts": [{"kind": "ee", "moving": "peg/e0", "fixed": "floor/e2"}], "dimension": 1,
             "feature": "edge-ee", "observations": [k, k], "start": goal, "end": goal},
        ],
        "path": path,
    }
