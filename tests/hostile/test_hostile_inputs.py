"""Hostile and careless input, table-driven: every case keeps the command line's promise.

Each case builds its inputs in a fresh folder (copies of a bundled scene, an exported
observation log, a model built from it, the bundled bags), breaks one thing, runs one
``apo`` command in-process (``apo_contacts.cli.main``) and asserts: exit code 2, exactly one
line on stderr of the form ``apo CMD: error: FILE: WHERE: PROBLEM`` naming what was wrong,
no traceback, and the folder unchanged byte for byte (an existing output file included).
A handful run as real subprocesses (``test_subprocess_cases``).
"""

import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from apo_contacts.cli import main

ROOT = Path(__file__).resolve().parents[2]
POSE_BAG = ROOT / "bags" / "peg_in_hole_poses"
STEREO_BAG = ROOT / "bags" / "chamfered_slot_stereo"
STEREO_SCENE = ROOT / "apo_cspace" / "apo_cspace" / "data" / "scenes" / "chamfered-slot.json"
ONE_LINE = re.compile(r"^apo [a-z-]+( [a-z]+)?: error: \S.*: \S.*$")
EXISTING = b"an existing file the failed command must leave as it was\n"


# --- the pristine inputs, made once -----------------------------------------------------------

@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """Folder with scene.json, obs.csv (exported from the bundled pose bag) and model.json."""
    from apo_contacts.scene import load_scene
    from apo_cspace.io import read_observations
    from apo_cspace.model import ModelParams, build_model

    d = tmp_path_factory.mktemp("pristine")
    assert main(["bag", "export", str(POSE_BAG), "--csv", str(d / "obs.csv"), "--scene", str(d / "scene.json")]) == 0
    scene = load_scene(d / "scene.json")
    t, poses = read_observations(d / "obs.csv")
    model = build_model(scene, t, poses, ModelParams.for_scene(scene, None))
    (d / "model.json").write_text(json.dumps(model.to_json()))
    return d


@dataclass
class Env:
    """One case's folder: copies of the pristine files, an existing output, helpers to break them."""

    d: Path

    def __getattr__(self, name):  # env.scene -> str path of scene.json, etc.
        files = {"scene": "scene.json", "obs": "obs.csv", "model": "model.json", "out": "out.json",
                 "csv": "out.csv", "bag": "bag", "stereo": "stereo"}
        if name in files:
            return str(self.d / files[name])
        raise AttributeError(name)

    def edit_json(self, name, fn):
        p = self.d / name
        data = json.loads(p.read_text())
        fn(data)  # edits in place (its return value is ignored)
        p.write_text(json.dumps(data))

    def write(self, name, content):
        p = self.d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(content if isinstance(content, bytes) else content.encode())
        return str(p)

    def edit_csv(self, fn):
        p = self.d / "obs.csv"
        lines = p.read_text().splitlines()
        p.write_text("\n".join(fn(lines)) + "\n")

    def pose_bag(self):
        shutil.copytree(POSE_BAG, self.d / "bag")
        return self.d / "bag"

    def stereo_bag(self):
        shutil.copytree(STEREO_BAG, self.d / "stereo")
        shutil.copy(STEREO_SCENE, self.d / "scene.json")  # the scene the bag records
        return self.d / "stereo"

    def edit_meta(self, fn, folder="bag"):
        import yaml

        p = self.d / folder / "metadata.yaml"
        doc = yaml.safe_load(p.read_text())
        new = fn(doc["rosbag2_bagfile_information"])
        p.write_text(yaml.safe_dump(doc if new is None else new))

    def edit_mcap(self, fn, folder="bag"):
        p = next((self.d / folder).glob("*.mcap"))
        p.write_bytes(fn(p.read_bytes()))


def _snapshot(root):
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            out[rel] = None if p.is_dir() else (p.read_bytes(), p.stat().st_mode)
    return out


# --- small builders of broken inputs ------------------------------------------------------------

def _set(path, value):
    """fn(data) setting data[path...] = value (path: keys and indices)."""
    def fn(data):
        node = data
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return fn


def _del(path):
    def fn(data):
        node = data
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]
    return fn


def _flip_log_time(data, message=10):
    """Flip 16 bytes starting at the stored log time of the bundled bag's 10th pose message."""
    from apo_msgs_py import bag as bagio

    times = [t for topic, _, t, _ in bagio.BagReader(POSE_BAG).messages() if topic == "/logged/peg/pose"]
    at = data.find(struct.pack("<Q", times[message]))
    assert at > 0
    b = bytearray(data)
    for k in range(16):
        b[at + k] ^= 0xFF
    return bytes(b)


def _rewrite_poses(env, edit):
    """A copy of the pose bag whose /logged/peg/pose messages went through edit(i, msg)."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message, serialize_message

    from apo_msgs_py import bag as bagio

    records, i = [], 0
    for topic, type_name, t, raw in bagio.BagReader(POSE_BAG).messages():
        if topic == "/logged/peg/pose":
            msg = deserialize_message(raw, PoseStamped)
            edit(i, msg)
            raw = serialize_message(msg)
            i += 1
        records.append((topic, type_name, t, raw))
    bagio.write_bag(env.d / "bag", records)


def _stamp_of(i, msg, prev={}):  # noqa: B006 - remembers the previous stamp on purpose
    if i == 4:
        prev["s"] = (msg.header.stamp.sec, msg.header.stamp.nanosec)
    if i == 5:
        msg.header.stamp.sec, msg.header.stamp.nanosec = prev["s"]


def _set_x_nan(i, msg):
    if i == 7:
        msg.pose.position.x = float("nan")


def _set_bad_quat(i, msg):
    if i == 9:
        msg.pose.orientation.w = 3.0


def _wrong_image_type_bag(env):
    from apo_perception import bagio

    w = bagio.StereoBagWriter(env.d / "stereo")
    w.write(bagio.LEFT_IMAGE, bagio.STRING, 0.0, bagio.typestore().types[bagio.STRING](data="not an image"))
    w.close()


def _bad_camera_info_bag(env, width=640, p=(0.0,) * 12):
    """A stereo bag whose left camera_info has a zero projection (or a given one)."""
    from apo_perception import bagio

    T = bagio.typestore().types
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    info = T[bagio.INFO](header=bagio._header(0.0, bagio.LEFT_FRAME), height=480, width=width,
                         distortion_model="plumb_bob", d=np.zeros(5), k=np.zeros(9), r=np.eye(3).ravel(),
                         p=np.array(p, float), binning_x=0, binning_y=0, roi=roi)
    w = bagio.StereoBagWriter(env.d / "stereo")
    w.write(bagio.LEFT_INFO, bagio.INFO, 0.0, info)
    w.close()


def _rows_resampled(lines, factor=200):
    """The log resampled `factor` times finer (a 64-row log as ~12800 rows at ~1.5 kHz)."""
    data = np.array([[float(v) for v in ln.split(",")[:4]] for ln in lines[1:]])
    t = np.linspace(data[0, 0], data[-1, 0], factor * len(data))
    cols = [np.interp(t, data[:, 0], data[:, j]) for j in range(4)]
    return [lines[0]] + [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]


def _million_rows(env):
    rows = "\n".join(f"{i * 1e-3:.3f},0,0.05,0" for i in range(1_000_000))
    (env.d / "obs.csv").write_text("t,x,y,theta\n" + rows + "\n")


def _nested(depth):
    return "[" * depth + "]" * depth


def _readonly_dir(env):
    p = env.d / "ro"
    p.mkdir()
    p.chmod(0o555)


IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


# --- the table ---------------------------------------------------------------------------------------

def model_argv(e, **kw):
    return ["model", "--scene", kw.get("scene", e.scene), "--observations", kw.get("obs", e.obs),
            "--output", kw.get("out", e.out), *kw.get("extra", [])]


def plot_argv(e, **kw):
    return ["plot", "--scene", kw.get("scene", e.scene), "--model", kw.get("model", e.model),
            "--out", kw.get("out", str(e.d / "pics")), *kw.get("extra", [])]


def exec_argv(e, **kw):
    return ["execute", "--scene", kw.get("scene", e.scene), "--model", kw.get("model", e.model),
            "--output", kw.get("out", e.out), *kw.get("extra", [])]


# (id, setup(env) or None, argv(env), needle in the error line)
SCENE_BREAKS = [
    ("non-utf8", lambda e: e.write("scene.json", b'{"name": "\xff\xfe"}'), "not UTF-8"),
    ("malformed", lambda e: e.write("scene.json", "{not json"), "malformed JSON"),
    ("empty", lambda e: e.write("scene.json", ""), "malformed JSON"),
    ("array", lambda e: e.write("scene.json", "[1, 2]"), "JSON object"),
    ("deep-nesting", lambda e: e.write("scene.json", _nested(100000)), "nested deeper"),
    ("no-moving", lambda e: e.edit_json("scene.json", _del(["moving"])), "moving"),
    ("moving-string", lambda e: e.edit_json("scene.json", _set(["moving"], "peg")), "moving"),
    ("fixed-empty", lambda e: e.edit_json("scene.json", _set(["fixed"], [])), "fixed"),
    ("fixed-object", lambda e: e.edit_json("scene.json", _set(["fixed"], {"a": 1})), "fixed"),
    ("fixed-entry-number", lambda e: e.edit_json("scene.json", _set(["fixed", 0], 7)), "fixed[0]"),
    ("clockwise", lambda e: e.edit_json("scene.json", lambda d: d["fixed"][0]["polygon"].reverse()), "clockwise"),
    ("self-crossing", lambda e: e.edit_json("scene.json", _set(["moving", "polygon"],
                                                               [[0, 0], [0.01, 0.01], [0.01, 0], [0, 0.01]])), "simple"),
    ("vertex-1e308", lambda e: e.edit_json("scene.json", _set(["fixed", 0, "polygon", 0, 0], 1e308)), "polygon[0]"),
    ("vertex-1e400", lambda e: e.write("scene.json", e.d.joinpath("scene.json").read_text().replace(
        "-0.1,", "-1e400,", 1)), "polygon"),
    ("vertex-NaN", lambda e: e.edit_json("scene.json", _set(["fixed", 1, "polygon", 1, 1], float("nan"))), "polygon[1]"),
    ("vertex-Infinity", lambda e: e.edit_json("scene.json", _set(["moving", "polygon", 2, 0], float("inf"))), "polygon[2]"),
    ("vertex-string", lambda e: e.edit_json("scene.json", _set(["moving", "polygon", 0, 1], "0.0")), "polygon[0]"),
    ("vertex-bool", lambda e: e.edit_json("scene.json", _set(["moving", "polygon", 0, 1], True)), "polygon[0]"),
    ("vertex-three-coords", lambda e: e.edit_json("scene.json", _set(["moving", "polygon", 1], [0, 0, 0])), "polygon[1]"),
    ("two-vertices", lambda e: e.edit_json("scene.json", _set(["moving", "polygon"], [[0, 0], [1, 0]])), "at least 3"),
    ("repeated-closing", lambda e: e.edit_json("scene.json", lambda d: d["moving"]["polygon"].append(
        list(d["moving"]["polygon"][0]))), "repeated"),
    ("duplicate-names", lambda e: e.edit_json("scene.json", _set(["fixed", 1, "name"], "left")), "not unique"),
    ("name-slash", lambda e: e.edit_json("scene.json", _set(["moving", "name"], "pe/g")), "must not contain"),
    ("name-number", lambda e: e.edit_json("scene.json", _set(["name"], 42)), "name"),
    ("tolerance-1e308", lambda e: e.edit_json("scene.json", _set(["tolerances", "ve"], 1e308)), "tolerances.ve"),
    ("tolerance-negative", lambda e: e.edit_json("scene.json", _set(["tolerances", "vv"], -0.001)), "tolerances.vv"),
    ("tolerance-string", lambda e: e.edit_json("scene.json", _set(["tolerances", "ee_angle"], "small")), "tolerances.ee_angle"),
    ("tolerances-list", lambda e: e.edit_json("scene.json", _set(["tolerances"], [0.001])), "tolerances"),
    ("thickness-zero", lambda e: e.edit_json("scene.json", _set(["thickness"], 0)), "thickness"),
    ("overlap", lambda e: e.edit_json("scene.json", _set(["fixed", 1, "polygon"],
                                                         [[-0.05, -0.05], [0.1, -0.05], [0.1, 0.0], [-0.05, 0.0]])), "overlaps"),
    ("is-a-folder", lambda e: (e.d / "scene.json").unlink() or (e.d / "scene.json").mkdir(), "folder"),
    ("missing", lambda e: (e.d / "scene.json").unlink(), "cannot read"),
]

OBS_BREAKS = [
    ("non-utf8", lambda e: e.write("obs.csv", b"t,x,y,theta\n0,0,\xff,0\n"), "not UTF-8"),
    ("empty", lambda e: e.write("obs.csv", ""), "empty file"),
    ("header-wrong", lambda e: e.edit_csv(lambda ls: ["time,x,y,theta"] + ls[1:]), "header"),
    ("header-only", lambda e: e.edit_csv(lambda ls: ls[:1]), "no observations"),
    ("nan", lambda e: e.edit_csv(lambda ls: ls[:5] + ["9,nan,0,0"] + ls[5:]), "not finite"),
    ("inf", lambda e: e.edit_csv(lambda ls: [ls[0], "0,inf,0,0"] + ls[2:]), "not finite"),
    ("text", lambda e: e.edit_csv(lambda ls: [ls[0], "0,zero,0,0"] + ls[2:]), "not a number"),
    ("three-columns", lambda e: e.edit_csv(lambda ls: [ls[0], "0,0,0"] + ls[2:]), "at least 4 columns"),
    ("time-backwards", lambda e: e.edit_csv(lambda ls: ls[:3] + [ls[1]] + ls[3:]), "not after"),
    ("time-duplicate", lambda e: e.edit_csv(lambda ls: ls[:3] + [ls[2]] + ls[3:]), "not after"),
    ("x-1e308", lambda e: e.edit_csv(lambda ls: [ls[0], "0,1e308,0,0"] + ls[2:]), "beyond"),
    ("t-1e15", lambda e: e.edit_csv(lambda ls: ls + ["1e15,0,0.05,0"]), "beyond"),
    ("theta-1e6", lambda e: e.edit_csv(lambda ls: [ls[0], "0,0,0.05,1e6"] + ls[2:]), "beyond"),
    ("theta-jump-not-a-wrap", lambda e: e.edit_csv(
        lambda ls: ls[:30] + [",".join(r.split(",")[:3] + [str(float(r.split(",")[3]) + 4.0)]) for r in ls[30:]]),
        "not a 2 pi wrap"),
    ("nul-byte", lambda e: e.write("obs.csv", b"t,x,y,theta\n0,0\x00,0,0\n"), "obs.csv"),
    ("huge-field", lambda e: e.write("obs.csv", "t,x,y,theta\n0," + "1" * 200000 + ",0,0\n"), "obs.csv"),
    ("is-a-folder", lambda e: (e.d / "obs.csv").unlink() or (e.d / "obs.csv").mkdir(), "folder"),
    ("missing", lambda e: (e.d / "obs.csv").unlink(), "cannot read"),
    ("resampled-1.5kHz", lambda e: e.edit_csv(_rows_resampled), "frame rate"),
    ("million-rows", _million_rows, "more than 50000 observations"),
]

MODEL_OPTION_BREAKS = [  # (id, argv extra, needle)
    ("sigma-negative", ["--sigma", "-1"], "--sigma"),
    ("sigma-nan", ["--sigma", "nan"], "--sigma"),
    ("sigma-1e308", ["--sigma", "1e308"], "--sigma"),
    ("sigma-text", ["--sigma", "abc"], "--sigma"),
    ("max-observations-zero", ["--max-observations", "0"], "--max-observations"),
    ("max-observations-10", ["--max-observations", "10"], "more than 10 observations"),
    ("max-rate-nan", ["--max-rate-hz", "nan"], "--max-rate-hz"),
    ("max-rate-1hz", ["--max-rate-hz", "1"], "frame rate"),
]

MODEL_BREAKS = [  # broken model JSON: for apo plot and apo execute alike
    ("non-utf8", lambda e: e.write("model.json", b'{"scene": "\xc3\x28"}'), "not UTF-8"),
    ("malformed", lambda e: e.write("model.json", '{"path": [[0, 0'), "malformed JSON"),
    ("deep-nesting", lambda e: e.write("model.json", _nested(50000)), "nested deeper"),
    ("a-list", lambda e: e.write("model.json", "[1, 2, 3]"), "JSON object"),
    ("path-missing", lambda e: e.edit_json("model.json", _del(["path"])), "path"),
    ("path-empty", lambda e: e.edit_json("model.json", _set(["path"], [])), "path"),
    ("path-nan", lambda e: e.edit_json("model.json", _set(["path", 3, 2], float("nan"))), "path[3][2]"),
    ("path-garbage", lambda e: e.edit_json("model.json", _set(["path", 4], "garbage")), "path[4]"),
    ("path-string-number", lambda e: e.edit_json("model.json", _set(["path", 5, 1], "0.1")), "path[5][1]"),
    ("path-1e308", lambda e: e.edit_json("model.json", _set(["path", 6, 1], 1e308)), "path[6][1]"),
    ("path-row-of-3", lambda e: e.edit_json("model.json", _set(["path", 2], [0, 0, 0])), "path[2]"),
    ("path-time-decreasing", lambda e: e.edit_json("model.json", _set(["path", 10, 0], -5.0)), "path[10][0]"),
    ("segments-integers", lambda e: e.edit_json("model.json", _set(["segments"], [1, 2, 3])), "segments[0]"),
    ("segments-object", lambda e: e.edit_json("model.json", _set(["segments"], {"a": 1})), "segments"),
    ("segment-kind", lambda e: e.edit_json("model.json", lambda d: [s for s in d["segments"] if s["contacts"]][0][
        "contacts"][0].__setitem__("kind", "xx")), "kind"),
    ("segment-feature-unknown", lambda e: e.edit_json("model.json", lambda d: [s for s in d["segments"] if s["contacts"]][0][
        "contacts"][0].__setitem__("fixed", "nowhere/e9")), "unknown feature"),
    ("segment-dimension", lambda e: e.edit_json("model.json", _set(["segments", 0, "dimension"], 7)), "dimension"),
    ("segment-start-missing", lambda e: e.edit_json("model.json", _del(["segments", 0, "start"])), "segments[0].start"),
    ("segment-range-strings", lambda e: e.edit_json("model.json", _set(["segments", 0, "observations"], ["a", "b"])),
     "segments[0].observations"),
    ("obs-segment-out-of-range", lambda e: e.edit_json("model.json", _set(["observations", 3, "segment"], 99)),
     "observations[3].segment"),
    ("obs-segment-bool", lambda e: e.edit_json("model.json", _set(["observations", 3, "segment"], True)),
     "observations[3].segment"),
    ("obs-t-string", lambda e: e.edit_json("model.json", _set(["observations", 2, "t"], "soon")), "observations[2].t"),
    ("obs-corrected-two", lambda e: e.edit_json("model.json", _set(["observations", 1, "corrected"], [0, 0])),
     "observations[1].corrected"),
    ("obs-entry-number", lambda e: e.edit_json("model.json", _set(["observations", 0], 5)), "observations[0]"),
    ("other-scene", lambda e: e.edit_json("model.json", _set(["scene"], "corner-pivot")), "not of"),
    ("scene-name-number", lambda e: e.edit_json("model.json", _set(["scene"], 12)), "scene"),
    ("coverage-garbage", lambda e: e.edit_json("model.json", _set(["coverage"], {"observations": "all"})), "coverage"),
    ("coverage-lies", lambda e: e.edit_json("model.json", _set(["coverage"], {"observations": 10, "expected": 64})),
     "coverage.observations"),
    ("missing", lambda e: (e.d / "model.json").unlink(), "cannot read"),
]

PLOT_ONLY = [
    ("corrected-missing", lambda e: e.edit_json("model.json", _del(["observations", 4, "corrected"])),
     None, "observations[4].corrected"),
    ("observations-empty", lambda e: e.edit_json("model.json", _set(["observations"], [])), None, "observations"),
    ("segments-empty", lambda e: e.edit_json("model.json", _set(["segments"], [])), None, "segments"),
    ("out-is-a-file", lambda e: e.write("pics", "a file"), None, "is a file"),
    ("out-under-a-file", lambda e: e.write("afile", "x"), lambda e: plot_argv(e, out=str(e.d / "afile" / "pics")),
     "is a file"),
    ("observations-count", lambda e: e.edit_csv(lambda ls: ls[:20]), lambda e: plot_argv(e, extra=["--observations", e.obs]),
     "rows but the model has"),
    ("observations-nan", lambda e: e.edit_csv(lambda ls: ls[:5] + ["9,nan,0,0"] + ls[5:]),
     lambda e: plot_argv(e, extra=["--observations", e.obs]), "not finite"),
    ("scene-broken", lambda e: e.write("scene.json", b"\xff"), None, "not UTF-8"),
]


def _shift_path_up(d):
    for row in d["path"]:
        row[2] += 0.03


def _scale_times(factor):
    def fn(d):
        for row in d["path"]:
            row[0] *= factor
    return fn


EXEC_ONLY = [  # (id, setup, argv or None, needle)
    ("path-3cm-up", lambda e: e.edit_json("model.json", _shift_path_up), None, "not the model's"),
    ("times-all-zero", lambda e: e.edit_json("model.json", _scale_times(0.0)), None, "timing is not the model's"),
    ("times-scaled-1e-4", lambda e: e.edit_json("model.json", _scale_times(1e-4)), None, "timing is not the model's"),
    ("times-scaled-3", lambda e: e.edit_json("model.json", _scale_times(3.0)), None, "timing is not the model's"),
    ("times-compressed-middle", lambda e: e.edit_json("model.json", lambda d: [
        r.__setitem__(0, d["path"][0][0]) for r in d["path"][: len(d["path"]) // 2]]), None, "compressed"),
    ("partial-model", lambda e: e.edit_json("model.json", lambda d: d.__setitem__(
        "coverage", {"observations": len(d["observations"]), "expected": 100})), None, "partial model"),
    ("speed-scale-1e-6", None, lambda e: exec_argv(e, extra=["--speed-scale", "1e-6"]), "s limit"),
    ("speed-scale-nan", None, lambda e: exec_argv(e, extra=["--speed-scale", "nan"]), "--speed-scale"),
    ("speed-scale-2", None, lambda e: exec_argv(e, extra=["--speed-scale", "2"]), "--speed-scale"),
    ("max-duration-negative", None, lambda e: exec_argv(e, extra=["--max-duration", "-1"]), "--max-duration"),
    ("max-duration-tiny", None, lambda e: exec_argv(e, extra=["--max-duration", "0.01"]), "s limit"),
    ("mode-bogus", None, lambda e: exec_argv(e, extra=["--mode", "teleport"]), "--mode"),
    ("output-is-a-folder", lambda e: (e.d / "outdir").mkdir(), lambda e: exec_argv(e, out=str(e.d / "outdir")), "folder"),
    ("output-under-a-file", None, lambda e: exec_argv(e, out=str(e.d / "out.json" / "r.json")), "is a file"),
    ("frames-is-a-file", None, lambda e: exec_argv(e, extra=["--frames", e.out]), "is a file"),
    ("scene-missing", lambda e: (e.d / "scene.json").unlink(), None, "cannot read"),
    ("penetrating", lambda e: e.edit_json("model.json", lambda d: [r.__setitem__(2, r[2] - 0.02) for r in d["path"]]),
     None, "refused"),
]

MODEL_OUTPUT = [
    ("output-is-a-folder", lambda e: (e.d / "outdir").mkdir(), lambda e: model_argv(e, out=str(e.d / "outdir")), "folder"),
    ("output-under-a-file", None, lambda e: model_argv(e, out=str(e.d / "out.json" / "m.json")), "is a file"),
    ("plot-is-a-file", None, lambda e: model_argv(e, extra=["--plot", e.out]), "is a file"),
    ("plot-under-a-file", None, lambda e: model_argv(e, extra=["--plot", str(e.d / "out.json" / "pics")]), "is a file"),
    ("output-empty-name", None, lambda e: model_argv(e, out=""), "file name"),
    ("output-in-proc", None, lambda e: model_argv(e, out="/proc/apo-hostile/m.json"), "m.json"),
]

META_BREAKS = [  # broken metadata.yaml of a pose bag copy: apo bag info
    ("version-nine", lambda m: m.__setitem__("version", "nine"), "version"),
    ("version-ten", lambda m: m.__setitem__("version", 10), "newer than 9"),
    ("number-as-path", lambda m: m.__setitem__("relative_file_paths", [42]), "relative_file_paths[0]"),
    ("path-escapes", lambda m: m.__setitem__("relative_file_paths", ["../../etc/passwd"]), "inside the bag folder"),
    ("two-files", lambda m: m.__setitem__("relative_file_paths", ["a.mcap", "b.mcap"]), "single-file"),
    ("storage-sqlite", lambda m: m.__setitem__("storage_identifier", "sqlite3"), "only mcap"),
    ("topic-not-mapping", lambda m: m["topics_with_message_count"].__setitem__(1, "a topic"),
     "topics_with_message_count[1]"),
    ("topic-metadata-list", lambda m: m["topics_with_message_count"][0].__setitem__("topic_metadata", [1]),
     "topic_metadata"),
    ("topic-name-number", lambda m: m["topics_with_message_count"][0]["topic_metadata"].__setitem__("name", 5),
     "topic_metadata.name"),
    ("qos-unparsable", lambda m: m["topics_with_message_count"][0]["topic_metadata"].__setitem__(
        "offered_qos_profiles", "- history: [unclosed"), "QoS YAML"),
    ("qos-unknown-policy", lambda m: m["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]
     .__setitem__("reliability", "sometimes"), "reliability policy"),
    ("qos-not-list", lambda m: m["topics_with_message_count"][0]["topic_metadata"].__setitem__(
        "offered_qos_profiles", 17), "offered_qos_profiles"),
    ("count-string", lambda m: m["topics_with_message_count"][0].__setitem__("message_count", "many"), "message_count"),
    ("topics-mapping", lambda m: m.__setitem__("topics_with_message_count", {"a": 1}), "topics_with_message_count"),
    ("root-list", lambda m: [m], "rosbag2_bagfile_information"),
    ("storage-missing", lambda m: m.__setitem__("relative_file_paths", ["gone.mcap"]), "missing"),
]

RAW_META_BREAKS = [
    ("yaml-error", "rosbag2_bagfile_information:\n  version: [9\n  storage_identifier: mcap\n" + "  x: 1\n" * 60, "malformed"),
    ("non-utf8", b"rosbag2_bagfile_information:\n  version: \xff\n", "not UTF-8"),
    ("yaml-tabs", "rosbag2_bagfile_information:\n\tversion: 9\n", "malformed"),
    ("empty", "", "rosbag2"),
]

MCAP_BREAKS = [  # broken MCAP of a pose bag copy: apo bag info and export alike
    ("last-byte-missing", lambda b: b[:-1], "truncated"),
    ("half", lambda b: b[: len(b) // 2], "truncated"),
    ("16-flipped-bytes", _flip_log_time, "CRC"),  # the chunk CRC the bag writer stores
    ("not-mcap", lambda b: b"this is not an mcap file at all", "magic"),
    ("empty", lambda b: b"", "bag"),
    ("trailing-garbage", lambda b: b + b"garbage", "after the closing magic"),
    ("opcode-flipped", lambda b: b[:8] + bytes([0xEE]) + b[9:], "opcode"),
]


def _cases():
    cases = []

    def add(cid, setup, argv, needle, slow=False):
        cases.append(pytest.param(setup, argv, needle, id=cid, marks=[pytest.mark.slow] if slow else []))

    for cid, setup, needle in SCENE_BREAKS:
        add(f"model-scene-{cid}", setup, model_argv, needle)
    for cid, setup, needle in SCENE_BREAKS[:12]:
        add(f"execute-scene-{cid}", setup, exec_argv, needle)
    for cid, setup, needle in SCENE_BREAKS[:6]:
        add(f"track-scene-{cid}", lambda e, s=setup: (e.stereo_bag(), s(e)),
            lambda e: ["track", "--bag", e.stereo, "--scene", e.scene, "-o", e.csv, "-q"], needle)
    for cid, setup, needle in OBS_BREAKS:
        add(f"model-obs-{cid}", setup, model_argv, needle)
    for cid, extra, needle in MODEL_OPTION_BREAKS:
        add(f"model-option-{cid}", None, lambda e, x=extra: model_argv(e, extra=x), needle)
    for cid, setup, argv, needle in MODEL_OUTPUT:
        add(f"model-{cid}", setup, argv, needle)
    for cid, setup, needle in MODEL_BREAKS:
        add(f"plot-model-{cid}", setup, plot_argv, needle)
        add(f"execute-model-{cid}", setup, exec_argv, needle)
    for cid, setup, argv, needle in PLOT_ONLY:
        add(f"plot-{cid}", setup, argv or plot_argv, needle)
    for cid, setup, argv, needle in EXEC_ONLY:
        add(f"execute-{cid}", setup, argv or exec_argv, needle)
    for cid, fn, needle in META_BREAKS:
        add(f"bag-info-meta-{cid}", lambda e, f=fn: (e.pose_bag(), e.edit_meta(f)), lambda e: ["bag", "info", e.bag], needle)
    for cid, text, needle in RAW_META_BREAKS:
        add(f"bag-info-rawmeta-{cid}", lambda e, t=text: (e.pose_bag(), e.write("bag/metadata.yaml", t)),
            lambda e: ["bag", "info", e.bag], needle)
    for cid, fn, needle in MCAP_BREAKS:
        add(f"bag-info-mcap-{cid}", lambda e, f=fn: (e.pose_bag(), e.edit_mcap(f)), lambda e: ["bag", "info", e.bag], needle)
        add(f"bag-export-mcap-{cid}", lambda e, f=fn: (e.pose_bag(), e.edit_mcap(f)),
            lambda e: ["bag", "export", e.bag, "--csv", e.csv, "--scene", e.out], needle)
    export = lambda e, **kw: ["bag", "export", kw.get("bag", str(POSE_BAG)), "--csv", kw.get("csv", e.csv),  # noqa: E731
                              *kw.get("extra", [])]
    for cid, setup, argv, needle in [
        ("topic-other-type", None, lambda e: export(e, extra=["--topic", "/demo/end"]), "not geometry_msgs/msg/PoseStamped"),
        ("topic-absent", None, lambda e: export(e, extra=["--topic", "/nope"]), "no topic /nope"),
        ("duplicate-stamps", lambda e: _rewrite_poses(e, _stamp_of), lambda e: export(e, bag=e.bag), "not after"),
        ("nan-pose", lambda e: _rewrite_poses(e, _set_x_nan), lambda e: export(e, bag=e.bag), "not finite"),
        ("broken-quaternion", lambda e: _rewrite_poses(e, _set_bad_quat), lambda e: export(e, bag=e.bag), "unit quaternion"),
        ("csv-is-a-folder", lambda e: (e.d / "csvdir").mkdir(), lambda e: export(e, csv=str(e.d / "csvdir")), "folder"),
        ("csv-under-a-file", None, lambda e: export(e, csv=str(e.d / "out.json" / "o.csv")), "is a file"),
        ("scene-under-a-file", None, lambda e: export(e, extra=["--scene", str(e.d / "out.json" / "s.json")]), "is a file"),
        ("scene-is-a-folder", lambda e: (e.d / "sdir").mkdir(), lambda e: export(e, extra=["--scene", str(e.d / "sdir")]),
         "folder"),
        ("bag-missing", None, lambda e: export(e, bag=str(e.d / "nobag")), "no such bag"),
        ("bag-is-a-file", None, lambda e: export(e, bag=e.scene), "not a bag folder"),
    ]:
        add(f"bag-export-{cid}", setup, argv, needle)
    track = lambda e, **kw: ["track", "--bag", kw.get("bag", e.stereo), "--scene", e.scene,  # noqa: E731
                             "-o", kw.get("out", e.csv), "-q"]
    for cid, setup, argv, needle in [
        ("image-topic-other-type", _wrong_image_type_bag, track, "not sensor_msgs/msg/Image"),
        ("camera-info-zero-focal", _bad_camera_info_bag, track, "focal lengths"),
        ("camera-info-zero-width", lambda e: _bad_camera_info_bag(e, width=0), track, "camera size"),
        ("camera-info-nan", lambda e: _bad_camera_info_bag(e, p=(float("nan"),) * 12), track, "finite"),
        ("bag-missing", None, track, "no such bag"),
        ("bag-not-mcap", lambda e: e.write("stereo/stereo_0.mcap", "junk"), track, "MCAP"),
        ("metadata-broken", lambda e: (e.stereo_bag(), e.write("stereo/metadata.yaml", "a: [")), track, "metadata"),
        ("metadata-version-nine", lambda e: (e.stereo_bag(), e.edit_meta(lambda m: m.__setitem__("version", "nine"),
                                                                          "stereo")), track, "version"),
        ("output-is-a-folder", lambda e: (e.stereo_bag(), (e.d / "odir").mkdir()), lambda e: track(e, out=str(e.d / "odir")),
         "folder"),
        ("output-under-a-file", lambda e: e.stereo_bag(), lambda e: track(e, out=str(e.d / "out.json" / "o.csv")), "is a file"),
        ("truncated", lambda e: (e.stereo_bag(), e.edit_mcap(lambda b: b[: len(b) // 8], "stereo")), track, "truncated"),
        ("scene-of-another-bag", lambda e: (e.stereo_bag(), shutil.copy(ROOT / "apo_cspace/apo_cspace/data/scenes/"
                                                                               "corner-pivot.json", e.scene)), track, "scene"),
    ]:
        add(f"track-{cid}", setup, argv, needle)
    for cid, setup, argv, needle in [
        ("rate-nan", None, lambda e: ["bag", "play", str(POSE_BAG), "--rate", "nan"], "--rate"),
        ("rate-negative", None, lambda e: ["bag", "play", str(POSE_BAG), "--rate", "-2"], "--rate"),
        ("rate-text", None, lambda e: ["bag", "play", str(POSE_BAG), "--rate", "fast"], "--rate"),
        ("record-nothing", None, lambda e: ["bag", "record"], "name topics"),
        ("record-output-exists", None, lambda e: ["bag", "record", "-a", "-o", e.out], "exists already"),
        ("record-output-under-a-file", None, lambda e: ["bag", "record", "-a", "-o", str(e.d / "out.json" / "bag")],
         "is a file"),
        ("info-missing", None, lambda e: ["bag", "info", str(e.d / "nobag")], "no such bag"),
        ("info-folder-without-bag", lambda e: (e.d / "empty").mkdir(), lambda e: ["bag", "info", str(e.d / "empty")],
         "not a bag folder"),
        ("launch-rate-nan", None, lambda e: ["launch", "demo", "--rate", "nan"], "--rate"),
        ("launch-bad-param", None, lambda e: ["launch", "graph", "-p", "nonsense"], "--param"),
        ("launch-what", None, lambda e: ["launch", "everything"], "argument"),
        ("demo-rate-zero", None, lambda e: ["demo", "--rate", "0"], "--rate"),
        ("demo-timeout-inf", None, lambda e: ["demo", "--timeout", "inf"], "--timeout"),
        ("demo-bag-missing", None, lambda e: ["demo", "--bag", str(e.d / "nobag")], "no such bag"),
        ("demo-bag-truncated", lambda e: (e.pose_bag(), e.edit_mcap(lambda b: b[:-1])), lambda e: ["demo", "--bag", e.bag],
         "truncated"),
        ("demo-output-exists", None, lambda e: ["demo", "--output", e.out], "exists already"),
        ("demo-output-under-a-file", None, lambda e: ["demo", "--output", str(e.d / "out.json" / "demo")], "is a file"),
    ]:
        add(f"graph-{cid}", setup, argv, needle)
    if not IS_ROOT:  # root writes into read-only folders anyway
        add("model-output-read-only-folder", _readonly_dir, lambda e: model_argv(e, out=str(e.d / "ro" / "m.json")),
            "not writable")
        add("execute-output-read-only-folder", _readonly_dir, lambda e: exec_argv(e, out=str(e.d / "ro" / "r.json")),
            "not writable")
    return cases


CASES = _cases()


def _stderr_lines(err):
    return [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("pybullet build time")]


@pytest.mark.parametrize("setup, argv, needle", CASES)
def test_hostile_input_keeps_the_promise(pristine, tmp_path, capsys, setup, argv, needle):
    env = Env(tmp_path)
    for name in ("scene.json", "obs.csv", "model.json"):
        shutil.copy(pristine / name, tmp_path / name)
    (tmp_path / "out.json").write_bytes(EXISTING)  # an existing output: must stay as it was
    if setup:
        setup(env)
    args = [str(a) for a in argv(env)]
    before = _snapshot(tmp_path)
    capsys.readouterr()
    try:
        code = main(args)
    except SystemExit as e:  # argparse
        code = e.code
    out, err = capsys.readouterr()
    lines = _stderr_lines(err)
    assert "Traceback" not in out + err
    assert code == 2, f"exit {code}; stderr: {err!r}"
    assert len(lines) == 1, f"stderr has {len(lines)} lines: {err!r}"
    assert ONE_LINE.match(lines[0]), lines[0]
    assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    assert _snapshot(tmp_path) == before, "the file system changed"


def test_table_is_big_enough():
    assert len(CASES) >= 150


# --- what the hostile cases must not break: the good paths ------------------------------------------

def test_wrapped_theta_is_unwrapped_not_modeled_as_motion(pristine, tmp_path, capsys):
    """A log whose theta jumps by +2 pi from row 32 models exactly as the unwrapped log."""
    lines = (pristine / "obs.csv").read_text().splitlines()
    wrapped = lines[:32] + [",".join(r.split(",")[:3] + [repr(float(r.split(",")[3]) + 2 * math.pi)])
                            for r in lines[32:]]
    (tmp_path / "w.csv").write_text("\n".join(wrapped) + "\n")
    assert main(["model", "--scene", str(pristine / "scene.json"), "--observations", str(tmp_path / "w.csv"),
                 "--output", str(tmp_path / "w.json"), "--quiet"]) == 0
    assert main(["model", "--scene", str(pristine / "scene.json"), "--observations", str(pristine / "obs.csv"),
                 "--output", str(tmp_path / "m.json"), "--quiet"]) == 0
    a, b = json.loads((tmp_path / "w.json").read_text()), json.loads((tmp_path / "m.json").read_text())
    assert [s["contacts"] for s in a["segments"]] == [s["contacts"] for s in b["segments"]]
    assert np.allclose(np.array(a["path"]), np.array(b["path"]), atol=1e-9)


def test_good_model_plots_and_executes(pristine, tmp_path, capsys):
    assert main(["plot", "--scene", str(pristine / "scene.json"), "--model", str(pristine / "model.json"),
                 "--out", str(tmp_path / "pics")]) == 0
    assert sorted(p.name for p in (tmp_path / "pics").iterdir()) == ["model_cspace.png", "model_scene.png"]
    assert main(["execute", "--scene", str(pristine / "scene.json"), "--model", str(pristine / "model.json"),
                 "--output", str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text())["success"]


def test_partial_model_runs_when_asked(pristine, tmp_path, capsys):
    m = json.loads((pristine / "model.json").read_text())
    m["coverage"] = {"observations": len(m["observations"]), "expected": 100}
    (tmp_path / "p.json").write_text(json.dumps(m))
    assert main(["execute", "--scene", str(pristine / "scene.json"), "--model", str(tmp_path / "p.json"),
                 "--output", str(tmp_path / "r.json"), "--allow-partial"]) == 0
    assert "partial model" in capsys.readouterr().out


def test_damaged_bag_exports_readable_part_when_asked(tmp_path, capsys):
    bag = tmp_path / "bag"
    shutil.copytree(POSE_BAG, bag)
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:-1])
    assert main(["bag", "export", str(bag), "--csv", str(tmp_path / "o.csv"), "--allow-damaged"]) == 0
    err = _stderr_lines(capsys.readouterr().err)
    assert len(err) == 1 and "warning" in err[0] and "truncated" in err[0]
    assert len((tmp_path / "o.csv").read_text().splitlines()) == 65


def test_all_or_none_leaves_nothing_on_error(tmp_path):
    from apo_contacts.outputs import all_or_none
    from apo_cspace.io import write_json

    (tmp_path / "a.json").write_bytes(EXISTING)
    with pytest.raises(RuntimeError), all_or_none():
        write_json(tmp_path / "a.json", {"new": 1})
        write_json(tmp_path / "sub" / "b.json", {"new": 2})
        raise RuntimeError("the second output failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    assert (tmp_path / "a.json").read_bytes() == EXISTING


# --- a handful as real processes ---------------------------------------------------------------------

SUBPROCESS = [
    ("model-scene-non-utf8", lambda d: (d / "scene.json").write_bytes(b"\xff\xfe"),
     lambda d: ["model", "--scene", d / "scene.json", "--observations", d / "obs.csv", "--output", d / "out.json"]),
    ("execute-times-zero", lambda d: Env(d).edit_json("model.json", _scale_times(0.0)),
     lambda d: ["execute", "--scene", d / "scene.json", "--model", d / "model.json", "--output", d / "out.json"]),
    ("bag-info-flipped", lambda d: (Env(d).pose_bag(), Env(d).edit_mcap(_flip_log_time)),
     lambda d: ["bag", "info", d / "bag"]),
    ("bag-play-missing", None, lambda d: ["bag", "play", d / "nobag"]),
    ("bag-play-qos-unparsable", lambda d: (Env(d).pose_bag(), Env(d).edit_meta(
        lambda m: m["topics_with_message_count"][0]["topic_metadata"].__setitem__("offered_qos_profiles", "- a: [x"))),
     lambda d: ["bag", "play", d / "bag"]),
    ("launch-demo-missing-bag", None, lambda d: ["launch", "demo", "--bag", d / "nobag"]),
    ("sigma-text", None, lambda d: ["model", "--scene", d / "scene.json", "--observations", d / "obs.csv",
                                    "--output", d / "out.json", "--sigma", "x"]),
]


@pytest.mark.parametrize("setup, argv", [pytest.param(s, a, id=i) for i, s, a in SUBPROCESS])
def test_subprocess_cases(pristine, tmp_path, setup, argv):
    for name in ("scene.json", "obs.csv", "model.json"):
        shutil.copy(pristine / name, tmp_path / name)
    (tmp_path / "out.json").write_bytes(EXISTING)
    if setup:
        setup(tmp_path)
    before = _snapshot(tmp_path)
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(100 + os.getpid() % 100)}
    r = subprocess.run([sys.executable, "-m", "apo_contacts.cli", *map(str, argv(tmp_path))], capture_output=True,
                       text=True, timeout=60, env=env)
    lines = _stderr_lines(r.stderr)
    assert "Traceback" not in r.stdout + r.stderr
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and ONE_LINE.match(lines[0]), r.stderr
    assert _snapshot(tmp_path) == before
