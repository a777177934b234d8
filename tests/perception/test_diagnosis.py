"""Which scene the tracker uses, and saying when tracking failed (exit 2, one line, CSV kept)."""

import json

import numpy as np
import pytest

from apo_contacts.cli import main
from apo_contacts.errors import InputError
from apo_perception.diagnosis import diagnose
from apo_perception.track import resolve_scene
from apo_perception.tracker import FrameResult


def _frames(trusted, dt=0.1):
    return [FrameResult(k * dt, "peg", planar=np.zeros(3) if ok else None) for k, ok in enumerate(trusted)]


def test_diagnose_share_and_gaps():
    assert diagnose(_frames([True] * 10)) is None
    assert "no frame of 4 trusted" in diagnose(_frames([False] * 4))
    assert "only 4 of 10" in diagnose(_frames([True] * 4 + [False] * 6))
    # 8 of 20 frames at 0.1 s untrusted in a row: a 0.9 s gap passes, 1.3 s does not
    assert diagnose(_frames([True] * 6 + [False] * 8 + [True] * 6)) is None
    assert "no frame trusted for 1.30 s" in diagnose(_frames([True] * 6 + [False] * 12 + [True] * 6))
    assert "no frame trusted for" in diagnose(_frames([False] * 12 + [True] * 20))  # from the start


def test_resolve_scene_rules(short_bag):
    _, scene, _ = short_bag
    bag = dict(scene.to_json(), moving_height=0.03, initial_pose=[0.0, 0.0, 0.0])
    raw = {k: v for k, v in scene.to_json().items() if k != "thickness"}
    s = resolve_scene(raw, dict(bag, thickness=0.02), "b")  # unstated keys come from the bag
    assert s.thickness == 0.02 and s.extra["moving_height"] == 0.03 and s.extra["initial_pose"] == [0.0, 0.0, 0.0]
    s = resolve_scene(dict(raw, thickness=0.015, moving_height=0.04), bag, "b")  # stated keys win
    assert s.thickness == 0.015 and s.extra["moving_height"] == 0.04
    assert resolve_scene(None, bag, "b").extra["moving_height"] == 0.03  # no --scene: the bag's
    with pytest.raises(InputError, match="moving_height: missing"):
        resolve_scene(dict(raw, thickness=0.015), {}, "b")
    with pytest.raises(InputError, match="no scene topic"):
        resolve_scene(None, None, "b")


def test_track_without_scene_file_uses_the_bags(short_bag, tmp_path):
    path, _, _ = short_bag
    out = tmp_path / "obs.csv"
    assert main(["track", "--bag", str(path), "-o", str(out), "-q"]) == 0
    rows = out.read_text().splitlines()
    assert rows[0].startswith("t,x,y,theta,") and "cam_x" in rows[0] and len(rows) - 1 >= 7


def test_failed_tracking_exits_2_with_one_line_and_keeps_the_csv(short_bag, tmp_path, capsys):
    """A scene stating the wrong moving_height (twice the recorded one): no pose fits, none is trusted."""
    path, scene, _ = short_bag
    wrong = tmp_path / "scene.json"
    wrong.write_text(json.dumps(dict(scene.to_json(), moving_height=0.06)))
    out = tmp_path / "obs.csv"
    code = main(["track", "--bag", str(path), "--scene", str(wrong), "-o", str(out), "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"apo track: error: {path}: tracking: ") and "trusted" in err[0]
    assert out.read_text().startswith("t,x,y,theta")
