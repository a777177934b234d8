"""Scene files (../shared/spec/formats.md): the moving part, the fixed parts and the tolerances.

``load_scene`` validates everything a later stage relies on (simple CCW polygons, unique
names, finite numbers, fixed parts that do not overlap) and raises ``InputError`` naming
the file, the field and the problem.
"""

from dataclasses import dataclass, field, fields

import numpy as np
import shapely

from apo_contacts.errors import InputError
from apo_contacts.inputs.files import read_json
from apo_contacts.inputs.values import MAX_COORD_M, is_number

# Default thresholds of the contact conditions (1)-(3), in metres / radians-ish (ee_angle
# is the 1 + n1.n2 band, dimensionless). Users set them from their tracker's noise.
DEFAULT_TOLERANCES = {"ve": 0.001, "vv": 0.001, "ee_angle": 0.02, "ee_offset": 0.001}
DEFAULT_THICKNESS = 0.015  # extrusion height of the parts in 3-D (m), for rendering and simulation
MAX_TOLERANCES = {"ve": 0.1, "vv": 0.1, "ee_angle": 2.0, "ee_offset": 0.1}  # beyond: everything touches
MAX_THICKNESS_M = 10.0


@dataclass(frozen=True)
class Tolerances:
    """Thresholds of the paper's contact conditions, fixed: |signed distance| < ve, etc."""

    ve: float = DEFAULT_TOLERANCES["ve"]
    vv: float = DEFAULT_TOLERANCES["vv"]
    ee_angle: float = DEFAULT_TOLERANCES["ee_angle"]
    ee_offset: float = DEFAULT_TOLERANCES["ee_offset"]

    def to_json(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Body:
    """A named simple CCW polygon; vertices in the body frame (moving) or the world (fixed)."""

    name: str
    polygon: np.ndarray = field(repr=False)

    def to_json(self):
        return {"name": self.name, "polygon": self.polygon.tolist()}


@dataclass(frozen=True)
class Scene:
    """One planar assembly scene: the moving part, the fixed parts and the tolerances."""

    name: str
    moving: Body
    fixed: tuple
    tolerances: Tolerances = Tolerances()
    thickness: float = DEFAULT_THICKNESS
    extra: dict = field(default_factory=dict, repr=False, compare=False)

    def fixed_body(self, name):
        for body in self.fixed:
            if body.name == name:
                return body
        raise KeyError(name)

    def to_json(self):
        out = dict(self.extra)
        out.update(
            {
                "name": self.name,
                "moving": self.moving.to_json(),
                "fixed": [b.to_json() for b in self.fixed],
                "tolerances": self.tolerances.to_json(),
                "thickness": self.thickness,
            }
        )
        return out


def load_scene(path):
    """Read and validate a scene JSON file; raises InputError on any problem."""
    return scene_from_json(read_json(path, "scene file"), source=path)


def scene_from_json(data, source="<scene>"):
    """Build a validated Scene from already parsed JSON."""
    if not isinstance(data, dict):
        raise InputError(source, None, "scene must be a JSON object")
    name = _name(data, "name", source, "name")
    moving_data = data.get("moving")
    if not isinstance(moving_data, dict):
        raise InputError(source, "moving", "missing or not an object")
    moving = _body(moving_data, source, "moving")
    fixed_data = data.get("fixed")
    if not isinstance(fixed_data, list) or not fixed_data:
        raise InputError(source, "fixed", "missing, not a list, or empty")
    fixed = tuple(_body(b, source, f"fixed[{i}]") for i, b in enumerate(fixed_data))
    names = [moving.name] + [b.name for b in fixed]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise InputError(source, "fixed" if i else "moving", f"object name {n!r} is not unique")
    tolerances = _tolerances(data.get("tolerances", {}), source)
    thickness = data.get("thickness", DEFAULT_THICKNESS)
    if not _is_number(thickness) or not 0 < thickness <= MAX_THICKNESS_M:
        raise InputError(source, "thickness", f"must be a positive number of metres up to {MAX_THICKNESS_M:g}")
    _check_no_overlap(fixed, source)
    known = {"name", "moving", "fixed", "tolerances", "thickness"}
    extra = {k: v for k, v in data.items() if k not in known}
    return Scene(name, moving, fixed, tolerances, float(thickness), extra)


_is_number = is_number


def _name(data, key, source, where):
    v = data.get(key)
    if not isinstance(v, str) or not v:
        raise InputError(source, where, "must be a non-empty string")
    if "/" in v or ":" in v:
        raise InputError(source, where, f"name {v!r} must not contain '/' or ':'")
    return v


def _body(data, source, where):
    if not isinstance(data, dict):
        raise InputError(source, where, "must be an object with name and polygon")
    name = _name(data, "name", source, f"{where}.name")
    poly = data.get("polygon")
    pw = f"{where}.polygon"
    if not isinstance(poly, list) or len(poly) < 3:
        raise InputError(source, pw, "must be a list of at least 3 [x, y] vertices")
    for i, v in enumerate(poly):
        if not (isinstance(v, list) and len(v) == 2 and all(_is_number(c) for c in v)):
            raise InputError(source, f"{pw}[{i}]", "vertex must be [x, y] with two finite numbers")
        if max(abs(c) for c in v) > MAX_COORD_M:
            raise InputError(source, f"{pw}[{i}]", f"vertex lies beyond {MAX_COORD_M:g} m of the origin")
    pts = np.array(poly, dtype=float)
    check_polygon(pts, source, pw)
    return Body(name, pts)


def check_polygon(pts, source="<polygon>", where="polygon"):
    """Raise InputError unless pts is a simple CCW polygon without repeated vertices."""
    n = len(pts)
    for i in range(n):
        if np.allclose(pts[i], pts[(i + 1) % n], rtol=0, atol=1e-12):
            what = "repeated closing vertex" if i == n - 1 else f"vertices {i} and {i + 1} coincide"
            raise InputError(source, where, f"{what} (list each vertex once)")
    ring = shapely.LinearRing(pts)
    if not ring.is_simple:
        raise InputError(source, where, "polygon is not simple (its edges cross)")
    area = 0.5 * float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
    if area <= 0:
        raise InputError(source, where, "polygon is clockwise (vertices must be counter-clockwise)")
    for i in range(n):
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if abs(cross) <= 1e-15 * max(1.0, float(np.abs(pts).max()) ** 2):
            raise InputError(source, f"{where}[{i}]", "vertex is collinear with its neighbours (drop it)")


def _tolerances(data, source):
    if not isinstance(data, dict):
        raise InputError(source, "tolerances", "must be an object")
    values = dict(DEFAULT_TOLERANCES)
    for key, v in data.items():
        if key not in DEFAULT_TOLERANCES:
            continue  # extra keys are allowed by the format
        if not _is_number(v) or not 0 < v <= MAX_TOLERANCES[key]:
            raise InputError(source, f"tolerances.{key}", f"must be a positive number up to {MAX_TOLERANCES[key]:g}")
        values[key] = float(v)
    return Tolerances(**values)


def _check_no_overlap(fixed, source):
    polys = [shapely.Polygon(b.polygon) for b in fixed]
    for i in range(len(polys)):
        for j in range(i + 1, len(polys)):
            area = polys[i].intersection(polys[j]).area
            scale = min(polys[i].area, polys[j].area)
            if area > 1e-9 * scale:
                raise InputError(
                    source, f"fixed[{j}]", f"{fixed[j].name!r} overlaps {fixed[i].name!r} (fixed parts may touch, never overlap)"
                )
