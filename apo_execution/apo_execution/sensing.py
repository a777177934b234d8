"""The contact state the model predicts against the one the sensors report (no ROS, no pybullet).

An expected contact is one of a segment's contacts whose features overlap at the pose the
executor believes the part is at (``active``); it lies on one fixed part, and moving the part
along its normal (the signed-distance gradient, apo_cspace.constraints) opens it. A sensed
contact point (part name, point, normal from the part toward the peg, force) belongs to the
expected contact on the same part whose normal it matches within an angle; any other felt
point is unexpected. The believed gap of an expected contact is its signed distance in the
model's scene at the believed pose: near 0 where the contact is felt in the world the model
was made in.
"""

import math
from dataclasses import dataclass

import numpy as np

from apo_contacts.contacts import format_contact_set
from apo_execution.contact_geom import active, distance_rows


@dataclass(frozen=True)
class Expected:
    """One expected contact at a pose: the contact, its fixed part, xy normal (2,), gap [m]."""

    contact: object
    part: str
    normal: np.ndarray
    gap: float

    def label(self):
        return format_contact_set([self.contact])


def expected_contacts(table, contacts, q, margin_m=0.0):
    """Expected (list) of the contacts active at pose q (x, y, theta) in the model's scene.

    vv contacts have no distance row: their normal is the bisector of the fixed vertex's edges."""
    out = []
    for c in sorted(contacts):
        if not active(table, c, q, margin_m):
            continue
        g, n = distance_rows(table, [c], q)
        if len(g):
            out.append(Expected(c, c.fixed.split("/")[0], n[0, :2] / np.hypot(*n[0, :2]), float(g[0])))
    return out


def match(expected, seen, max_angle_rad):
    """Index into ``expected`` of each seen point (list of (part, point, normal, force)); -1: none."""
    cos_tol = math.cos(max_angle_rad)
    idx = []
    for part, _, n, _ in seen:
        best, k = cos_tol, -1
        for i, e in enumerate(expected):
            d = float(np.dot(e.normal, n))
            if e.part == part and d >= best:
                best, k = d, i
        idx.append(k)
    return idx


def felt_forces(expected, seen, idx, touch_n):
    """Normal force felt on each expected contact (len(expected),) and the unexpected points
    (the seen rows matched to none) pressing harder than ``touch_n``."""
    f = np.zeros(len(expected))
    other = []
    for row, k in zip(seen, idx, strict=True):
        if k >= 0:
            f[k] += row[3]
        elif row[3] > touch_n:
            other.append(row)
    return f, other


def seen_json(seen, limit=6):
    """A compact JSON view of sensed points: per part, summed force and the mean normal."""
    parts = {}
    for part, p, n, f in seen:
        d = parts.setdefault(part, {"part": part, "force_n": 0.0, "point": np.zeros(2), "normal": np.zeros(2)})
        d["force_n"] += f
        d["point"] += f * p
        d["normal"] += f * n
    out = []
    for d in list(parts.values())[:limit]:
        w = max(d["force_n"], 1e-12)
        n = d["normal"] / max(np.hypot(*d["normal"]), 1e-12)
        out.append({"part": d["part"], "force_n": round(float(d["force_n"]), 4),
                    "point": [round(float(v), 6) for v in d["point"] / w], "normal": [round(float(v), 4) for v in n]})
    return out
