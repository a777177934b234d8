"""``apo model`` / ``apo plot`` as a user runs them: files in, files out, clear errors."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from apo_cspace.io import write_observations
from apo_cspace.synth import generate, load_builtin


def _apo(*args):
    return subprocess.run([sys.executable, "-m", "apo_contacts.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def demo_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("demo")
    scene, motion = load_builtin("peg-in-hole")
    demo = generate(scene, motion, np.random.default_rng(0), sigma_xy=0.0005, sigma_theta=math.radians(0.3))
    (d / "scene.json").write_text(json.dumps(scene.to_json()))
    write_observations(d / "obs.csv", demo.t, demo.observed)
    return d


def test_model_and_plot(demo_files, tmp_path):
    out = tmp_path / "m.json"
    r = _apo("model", "--scene", str(demo_files / "scene.json"), "--observations", str(demo_files / "obs.csv"),
             "--output", str(out), "--plot", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "segments" in r.stdout and "s0:" in r.stdout
    model = json.loads(out.read_text())
    assert model["segments"][0]["contacts"] == []
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["model_cspace.png", "model_scene.png"]
    assert all((tmp_path / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda s, o: s.write_text("{not json"), "malformed JSON"),
        (lambda s, o: s.write_text(json.dumps({**json.loads(s.read_text()), "fixed": [
            {"name": "cw", "polygon": [[0, 0], [0, 1], [1, 1], [1, 0]]}]})), "clockwise"),
        (lambda s, o: o.write_text("t,x,y,theta\n0,0,0,0\n0.1,nan,0,0\n"), "not finite"),
        (lambda s, o: o.write_text("t,x,y,theta\n"), "no observations"),
        (lambda s, o: o.write_text("t,x,y,theta\n1,0,0,0\n0.5,0,0,0\n"), "not after"),
    ],
)
def test_bad_input_exit_2_one_line_no_output(demo_files, tmp_path, mutate, needle):
    scene = tmp_path / "scene.json"
    obs = tmp_path / "obs.csv"
    scene.write_text((demo_files / "scene.json").read_text())
    obs.write_text((demo_files / "obs.csv").read_text())
    mutate(scene, obs)
    out = tmp_path / "m.json"
    r = _apo("model", "--scene", str(scene), "--observations", str(obs), "--output", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("apo model: error: ")
    assert not out.exists()
