"""Track a stereo bag end to end: bag frames -> ``Tracker`` -> per-frame results.

Which scene (``resolve_scene``): the caller's (``apo track --scene``) when given, else
the bag's ``scene`` topic. Given both, the caller's geometry (``moving``, ``fixed``,
``tolerances``) wins; each of ``thickness``, ``moving_height`` and ``initial_pose`` is
taken from the caller's scene if it states it, else from the bag's. ``thickness`` and
``moving_height`` stated by neither are an error (never defaulted). The initial pose is
rough (a prior, never a later frame's truth); without one the first frame is registered
globally.
"""

import warnings

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.scene import scene_from_json
from apo_perception.bagio import StereoBag
from apo_perception.stereo import rectify, rectify_maps
from apo_perception.tracker import Tracker, TrackerConfig


def scene_mismatch(scene, bag_scene_json, thickness_stated=True):
    """Name of the first geometry field where the bag's recorded scene differs, or None."""
    if not bag_scene_json:
        return None
    mine = scene.to_json()
    for key in ("moving", "fixed", "thickness") if thickness_stated else ("moving", "fixed"):
        if key in bag_scene_json and bag_scene_json[key] != mine.get(key):
            return key
    return None


STATED = ("thickness", "moving_height", "initial_pose")  # per key: the caller's scene, else the bag's


def resolve_scene(given, bag_scene_json, bag_path):
    """The scene to track with (see the module docstring).

    ``given``: None, the raw scene JSON (dict, as in the file) or a ``Scene`` (whose
    ``thickness`` counts as stated).
    """
    bag = bag_scene_json or {}
    if given is None:
        if not bag:
            raise InputError(bag_path, "scene", "no scene topic in the bag and no --scene given")
        data, source = dict(bag), f"{bag_path}: scene"
    else:
        data = dict(given.to_json()) if hasattr(given, "to_json") else dict(given)
        source = "scene"
        for key in STATED:
            if key not in data and key in bag:
                data[key] = bag[key]
    for key in ("thickness", "moving_height"):
        if key not in data:
            raise InputError(source, key, f"missing: the tracker needs the {key} [m] (state it in the scene "
                                          "or the bag's scene topic)")
    return scene_from_json(data, source=source)


def track_bag(bag_path, scene=None, config=None, on_frame=None):
    """Track every frame of a stereo bag; returns (list of FrameResult, StereoBag).

    ``scene``: None (the bag's), a raw scene JSON dict or a ``Scene`` (``resolve_scene``).

    ``on_frame(result)`` is called per frame. Frames before a damaged part of the file
    are tracked; ``bag.damage`` then names the problem (the caller decides the exit).
    """
    config = config or TrackerConfig()
    bag = StereoBag(bag_path)
    tracker, maps, results = None, None, []
    for frame in bag.frames():
        if tracker is None:
            if scene is not None:
                given = scene if hasattr(scene, "to_json") else scene_from_json(scene, source="scene")
                if bag.scene_json and bag.scene_json.get("name") not in (None, given.name):
                    raise InputError(bag_path, "scene", f"bag records scene {bag.scene_json.get('name')!r}, not {given.name!r}")
                bad = scene_mismatch(given, bag.scene_json, hasattr(scene, "to_json") or "thickness" in scene)
                if bad:
                    warnings.warn(f"{bag_path}: the bag was recorded with a different scene {bad!r} than the one given",
                                  stacklevel=2)
            scene = resolve_scene(scene, bag.scene_json, bag_path)
            init = scene.extra.get("initial_pose")
            if init is not None and (len(init) != 3 or not np.all(np.isfinite(init))):
                raise InputError("scene", "initial_pose", "must be [x, y, theta]")
            size = (bag.rig.width, bag.rig.height)
            maps = [rectify_maps(i["k"], i["d"], i["r"], i["p"], size) for i in (bag.left_info, bag.right_info)]
            tracker = Tracker(scene, bag.rig, config, initial_pose=init)
        if frame.left.shape != (bag.rig.height, bag.rig.width):
            raise InputError(bag_path, f"t={frame.t:.3f}", f"image {frame.left.shape[::-1]} differs from camera_info size")
        res = tracker.step(frame.t, rectify(frame.left, maps[0]), rectify(frame.right, maps[1]))
        results.append(res)
        if on_frame:
            on_frame(res)
    return results, bag


def planar_truth(bag, part, times):
    """Ground-truth (x, y, theta) of ``part`` at ``times`` (NaN where the bag has none)."""
    from apo_perception.tracker import planar_from_matrix

    gt = bag.ground_truth.get(part, {})
    out = np.full((len(times), 3), np.nan)
    for i, t in enumerate(times):
        T = gt.get(t)
        if T is None:
            near = [k for k in gt if abs(k - t) < 1e-6]
            T = gt[near[0]] if near else None
        if T is not None:
            out[i] = planar_from_matrix(T)[0]
    return out
