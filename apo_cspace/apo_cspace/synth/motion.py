"""Motion files: a scripted demonstration as a sequence of legs (JSON).

Format (units metres and radians, theta unwrapped)::

    {
      "name": "peg-in-hole-insert",
      "scene": "peg-in-hole",            # optional: the builtin scene it was written for
      "start": [x, y, theta],            # pose at t = 0 (leg 0 starts here)
      "frames": 64,                      # optional: default frame count of the demo
      "legs": [
        {"name": "approach", "duration": 1.5,
         "free": [[x, y, theta], ...],   # waypoints after the leg's start, straight between
         "until": {"made": CONTACT}},    # optional: stop the instant CONTACT is made
        {"name": "slide", "duration": 1.0,
         "contacts": [CONTACT, ...],     # declared reduced contact set, kept throughout
         "target": [x, y, theta],        # commanded pose; or {"x": .., "theta": ..}: the
                                         # leg's start with these coordinates replaced
         "via": [[x, y, theta], ...],    # optional commanded poses on the way to the target
         "until": STOP,                  # default "target"
         "keep_theta": false}            # optional: the hand holds theta as commanded
                                         # (in-slice projection) instead of yielding
      ]
    }

``CONTACT`` is a formats.md contact ``{"kind": "ve", "moving": "peg/v0", "fixed": "left/e2"}``.
``STOP`` is one of ``"target"`` (the commanded target is reached), ``{"made": CONTACT}``
(another contact is made; the exact instant by bracketed root finding on its
constraint), ``{"breaks": CONTACT}`` (a declared contact reaches the end of its extent,
e.g. a vertex the end of its edge), or ``{"x" | "y" | "theta": value}`` (that coordinate
reaches the value). A contact leg moves quasi-statically: the commanded pose goes
straight from the leg's start to the target and the part sits at its weighted-nearest
configuration on the declared contacts' manifold (a stiff spring, frictionless
contacts). Each leg starts exactly where the previous one ended.
"""

import math
from dataclasses import dataclass

import numpy as np

from apo_contacts.contacts import KINDS, Contact, reduce_contacts
from apo_contacts.errors import InputError
from apo_contacts.inputs.files import read_json

COORDS = ("x", "y", "theta")
# feature kinds each contact kind pairs: (moving, fixed)
_KIND_FEATURES = {"ve": ("mv", "fe"), "ev": ("me", "fv"), "vv": ("mv", "fv"), "ee": ("me", "fe")}


@dataclass(frozen=True)
class Stop:
    """How a leg ends: kind in {"target", "made", "breaks", "coordinate"}."""

    kind: str
    contact: Contact = None
    coord: int = -1
    value: float = 0.0


@dataclass(frozen=True)
class Leg:
    """One leg: free (waypoints) or in contact (declared set + commanded target)."""

    index: int
    name: str
    duration: float
    contacts: frozenset  # empty for a free leg
    waypoints: np.ndarray = None  # (k, 3), free legs
    target: dict = None  # contact legs: {coord index: value}
    stop: Stop = Stop("target")
    keep_theta: bool = False
    via: np.ndarray = None  # (k, 3) commanded via poses of a contact leg

    @property
    def free(self):
        return self.waypoints is not None


@dataclass(frozen=True)
class Motion:
    name: str
    start: np.ndarray
    legs: tuple
    frames: int = 64
    scene: str = None
    source: str = "<motion>"


def load_motion(path, table):
    """Read and validate a motion JSON file against a scene's FeatureTable."""
    return motion_from_json(read_json(path, "motion file"), table, source=str(path))


def motion_from_json(data, table, source="<motion>"):
    """Build a validated Motion from parsed JSON; names are checked against ``table``."""
    if not isinstance(data, dict):
        raise InputError(source, None, "motion must be a JSON object")
    name = data.get("name", "motion")
    if not isinstance(name, str) or not name:
        raise InputError(source, "name", "must be a non-empty string")
    start = _pose(data.get("start"), source, "start")
    frames = data.get("frames", 64)
    if not isinstance(frames, int) or isinstance(frames, bool) or frames < 2:
        raise InputError(source, "frames", "must be an integer >= 2")
    legs_data = data.get("legs")
    if not isinstance(legs_data, list) or not legs_data:
        raise InputError(source, "legs", "missing, not a list, or empty")
    legs = tuple(_leg(d, i, table, source) for i, d in enumerate(legs_data))
    scene = data.get("scene")
    if scene is not None and not isinstance(scene, str):
        raise InputError(source, "scene", "must be a string (a scene name)")
    return Motion(name, start, legs, frames, scene, source)


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _pose(v, source, where):
    if not (isinstance(v, list) and len(v) == 3 and all(_number(c) for c in v)):
        raise InputError(source, where, "pose must be [x, y, theta] with three finite numbers")
    return np.array(v, dtype=float)


def parse_contact(d, table, source, where):
    """A formats.md contact object -> Contact, with names and kinds checked."""
    if not isinstance(d, dict) or set(d) != {"kind", "moving", "fixed"}:
        raise InputError(source, where, 'contact must be {"kind": K, "moving": F, "fixed": G}')
    kind, moving, fixed = d["kind"], d["moving"], d["fixed"]
    if kind not in KINDS:
        raise InputError(source, f"{where}.kind", f"unknown contact kind {kind!r} (one of {', '.join(KINDS)})")
    want = _KIND_FEATURES[kind]
    for key, name, w in (("moving", moving, want[0]), ("fixed", fixed, want[1])):
        try:
            got = table.index(name)
        except (KeyError, TypeError):
            raise InputError(source, f"{where}.{key}", f"unknown feature name {name!r}") from None
        if got[0] != w:
            label = {"mv": "a moving vertex", "me": "a moving edge", "fv": "a fixed vertex", "fe": "a fixed edge"}[w]
            raise InputError(source, f"{where}.{key}", f"{name!r} is not {label} (needed by a {kind} contact)")
    j = table.index(fixed)[1]
    seam = table.fe_seam[j] if want[1] == "fe" else table.fv_seam[j]
    if seam:
        raise InputError(source, f"{where}.fixed", f"{fixed!r} is a seam between fixed parts and makes no contact")
    return Contact(kind, moving, fixed)


def _leg(d, i, table, source):
    w = f"legs[{i}]"
    if not isinstance(d, dict):
        raise InputError(source, w, "leg must be an object")
    name = d.get("name", f"leg{i}")
    if not isinstance(name, str):
        raise InputError(source, f"{w}.name", "must be a string")
    w = f"legs[{i}] ({name})"
    dur = d.get("duration")
    if not _number(dur) or dur <= 0:
        raise InputError(source, f"{w}.duration", "must be a positive number of seconds")
    has_free, has_contacts = "free" in d, "contacts" in d
    if has_free == has_contacts:
        raise InputError(source, w, 'a leg has exactly one of "free" (waypoints) or "contacts"')
    stop = _stop(d.get("until", "target"), table, source, f"{w}.until")
    if has_free:
        pts = d["free"]
        if not isinstance(pts, list) or not pts:
            raise InputError(source, f"{w}.free", "must be a non-empty list of [x, y, theta] waypoints")
        way = np.array([_pose(p, source, f"{w}.free[{k}]") for k, p in enumerate(pts)])
        if "via" in d or "target" in d:
            raise InputError(source, w, 'a free leg takes "free" waypoints, not "target"/"via"')
        if stop.kind not in ("target", "made"):
            raise InputError(source, f"{w}.until", 'a free leg stops at its last waypoint or "made" a contact')
        return Leg(i, name, float(dur), frozenset(), waypoints=way, stop=stop)
    cl = d["contacts"]
    if not isinstance(cl, list) or not cl:
        raise InputError(source, f"{w}.contacts", "must be a non-empty list of contacts")
    contacts = [parse_contact(c, table, source, f"{w}.contacts[{k}]") for k, c in enumerate(cl)]
    cset = frozenset(contacts)
    if len(cset) != len(contacts):
        raise InputError(source, f"{w}.contacts", "a contact is listed twice")
    reduced = reduce_contacts(cset, table)
    if reduced != cset:
        extra = ", ".join(str(c) for c in sorted(cset - reduced))
        raise InputError(source, f"{w}.contacts", f"not a reduced contact set: {extra} implied by the others")
    target = d.get("target")
    if isinstance(target, list):
        tgt = dict(enumerate(_pose(target, source, f"{w}.target")))
    elif isinstance(target, dict) and target and set(target) <= set(COORDS) and all(map(_number, target.values())):
        tgt = {COORDS.index(k): float(v) for k, v in target.items()}
    else:
        raise InputError(source, f"{w}.target", 'must be [x, y, theta] or an object of "x", "y", "theta" values')
    if stop.kind == "breaks" and stop.contact not in cset:
        raise InputError(source, f"{w}.until", f"breaks {stop.contact} which the leg does not declare")
    if stop.kind == "made" and stop.contact in cset:
        raise InputError(source, f"{w}.until", f"{stop.contact} is already declared")
    keep = d.get("keep_theta", False)
    if not isinstance(keep, bool):
        raise InputError(source, f"{w}.keep_theta", "must be true or false")
    via = d.get("via")
    if via is not None:
        if not isinstance(via, list) or not via:
            raise InputError(source, f"{w}.via", "must be a non-empty list of [x, y, theta] poses")
        via = np.array([_pose(p, source, f"{w}.via[{k}]") for k, p in enumerate(via)])
    return Leg(i, name, float(dur), cset, target=tgt, stop=stop, keep_theta=keep, via=via)


def _stop(v, table, source, where):
    if v == "target":
        return Stop("target")
    if isinstance(v, dict) and len(v) == 1:
        ((key, val),) = v.items()
        if key in ("made", "breaks"):
            c = parse_contact(val, table, source, f"{where}.{key}")
            if key == "made" and c.kind == "vv":
                raise InputError(source, where, "a vv contact is reached by 'breaks' of a ve/ev at its edge's end")
            return Stop(key, contact=c)
        if key in COORDS and _number(val):
            return Stop("coordinate", coord=COORDS.index(key), value=float(val))
    raise InputError(source, where, 'must be "target", {"made": C}, {"breaks": C} or {"x"|"y"|"theta": value}')
