"""Bundled scenes/motions and writers of a Demo: observation CSV and ground-truth JSON."""

import json
from pathlib import Path

import numpy as np

from apo_contacts.contacts import format_contact_set
from apo_contacts.features import FeatureTable
from apo_contacts.scene import load_scene
from apo_cspace.io import write_text
from apo_cspace.synth.motion import load_motion


def _data_dir(kind):
    return Path(__file__).resolve().parent.parent / "data" / kind


def builtin_names():
    """Names of the bundled demonstrations: the motions (each names its scene, or shares its name)."""
    return sorted(p.name[:-5] for p in _data_dir("motions").iterdir() if p.name.endswith(".json"))


def builtin_scene_names():
    return sorted(p.name[:-5] for p in _data_dir("scenes").iterdir() if p.name.endswith(".json"))


def builtin_scene_path(name):
    return str(_data_dir("scenes") / f"{name}.json")


def builtin_motion_path(name):
    return str(_data_dir("motions") / f"{name}.json")


def motion_scene_name(path):
    """The scene a motion file names ("scene"), else None; unreadable files give None."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError):
        return None
    name = data.get("scene") if isinstance(data, dict) else None
    return name if isinstance(name, str) and name else None


def load_builtin(name):
    """(Scene, Motion) of a bundled demonstration; KeyError for an unknown name."""
    if name not in builtin_names():
        raise KeyError(f"no builtin demonstration {name!r} (have: {', '.join(builtin_names())})")
    path = builtin_motion_path(name)
    scene = load_scene(builtin_scene_path(motion_scene_name(path) or name))
    return scene, load_motion(path, FeatureTable(scene))


def peg_in_hole_with_clearance(clearance_m):
    """The bundled peg-in-hole scene with its hole walls moved to a total clearance (m)."""
    from apo_contacts.scene import scene_from_json

    scene, _ = load_builtin("peg-in-hole")
    d = scene.to_json()
    peg = scene.moving.polygon
    h = 0.5 * (peg[:, 0].max() - peg[:, 0].min() + clearance_m)
    walls = {"left": [[-0.10, -0.05], [-h, -0.05], [-h, 0.0], [-0.10, 0.0]],
             "right": [[h, -0.05], [0.10, -0.05], [0.10, 0.0], [h, 0.0]]}
    for body in d["fixed"]:
        body["polygon"] = walls.get(body["name"], body["polygon"])
    d["name"] = f"peg-in-hole-{clearance_m * 1e3:.1f}mm"
    return scene_from_json(d)


def peg_in_hole_with_extra_vertices(count):
    """(Scene, Motion): the bundled peg-in-hole with ``count`` more fixed vertices, for cost scaling.

    They form 2 mm teeth on the far outer sides of the left block and the floor (their last
    edges, so every feature the motion names keeps its name), away from any contact.
    """
    from apo_contacts.scene import scene_from_json

    scene, _ = load_builtin("peg-in-hole")
    d = scene.to_json()
    shares = {"left": (count + 1) // 2, "floor": count // 2}
    for body in d["fixed"]:
        k = shares.get(body["name"], 0)
        if not k:
            continue
        (x0, y0), (_, y1) = body["polygon"][-1], body["polygon"][0]  # the last edge runs down x = x0
        ys = np.linspace(y0, y1, k + 2)[1:-1]
        body["polygon"] += [[x0 - 0.002 * (j % 2 == 0), float(y)] for j, y in enumerate(ys)]
    d["name"] = f"peg-in-hole+{count}v"
    scene = scene_from_json(d)
    return scene, load_motion(builtin_motion_path("peg-in-hole"), FeatureTable(scene))


def observations_csv(demo):
    """The formats.md observation CSV: t,x,y,theta, then extra columns outlier,segment."""
    seg = np.full(len(demo.t), -1)
    for k, s in enumerate(demo.true_segments):
        seg[s.first : s.last + 1] = k
    lines = ["t,x,y,theta,outlier,segment"]
    for i in range(len(demo.t)):
        x, y, th = demo.observed[i]
        lines.append(f"{demo.t[i]:.9f},{x:.9f},{y:.9f},{th:.9f},{int(demo.outlier[i])},{seg[i]}")
    return "\n".join(lines) + "\n"


def _contacts_json(cs):
    return [c.to_json() for c in sorted(cs)]


def truth_json(demo):
    """Ground truth as a JSON-ready dict: frames (t, true pose, contacts), segments and legs."""

    def seg(s):
        return {
            "leg": s.leg,
            "name": s.name,
            "contacts": _contacts_json(s.contacts),
            "label": format_contact_set(s.contacts),
            "observations": [s.first, s.last],
            "t_start": s.t_start,
            "t_end": s.t_end,
            "start": s.start.tolist(),
            "end": s.end.tolist(),
        }

    dist = demo.transition_distance
    out = {
        "scene": demo.scene.name,
        "motion": demo.motion.name,
        "source": demo.source,
        "seed": demo.seed if isinstance(demo.seed, (int, type(None))) else str(demo.seed),
        "sigma_xy": demo.sigma_xy,
        "sigma_theta": demo.sigma_theta,
        "frames": [
            {
                "t": float(demo.t[i]),
                "pose": demo.true_poses[i].tolist(),
                "observed": demo.observed[i].tolist(),
                "outlier": bool(demo.outlier[i]),
                "transition": bool(demo.at_transition[i]),
                "contacts": _contacts_json(demo.true_contacts[i]),
            }
            for i in range(len(demo.t))
        ],
        "segments": [seg(s) for s in demo.true_segments],
        "legs": [seg(s) for s in demo.legs],
    }
    if dist is not None:  # simulated: distance of each true pose to the nearest state change (m)
        for frame, d in zip(out["frames"], dist, strict=True):
            frame["transition_distance"] = float(d) if np.isfinite(d) else None
    return out


def save_observations_csv(demo, path):
    write_text(path, observations_csv(demo))


def save_truth_json(demo, path):
    write_text(path, json.dumps(truth_json(demo), indent=1) + "\n")
