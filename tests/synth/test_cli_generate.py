"""`apo generate` writes scene.json, observations.csv (formats.md) and truth.json."""

import csv
import json

import numpy as np

from apo_contacts.cli import main
from apo_contacts.scene import load_scene


def test_generate_writes_three_files(tmp_path, capsys):
    out = tmp_path / "demo"
    rc = main(
        [
            "generate",
            "--scene",
            "peg-in-hole",
            "--motion",
            "peg-in-hole",
            "--seed",
            "4",
            "--frames",
            "80",
            "--sigma-xy",
            "0.001",
            "--sigma-theta",
            "0.01",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    scene = load_scene(out / "scene.json")
    assert scene.name == "peg-in-hole" and len(scene.fixed) == 3
    with open(out / "observations.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0][:4] == ["t", "x", "y", "theta"] and len(rows) == 81
    obs = np.array([[float(v) for v in r[:4]] for r in rows[1:]])
    assert np.all(np.diff(obs[:, 0]) > 0)
    truth = json.loads((out / "truth.json").read_text(encoding="utf-8"))
    true = np.array([f["pose"] for f in truth["frames"]])
    assert 0.0005 < np.std(obs[:, 1:3] - true[:, :2]) < 0.002
    assert [len(s["contacts"]) for s in truth["segments"]] == [0, 1, 1, 2, 1, 1, 2]


def test_generate_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "m.json"
    bad.write_text(
        json.dumps(
            {
                "scene": "peg-in-hole",
                "start": [0, 0.1, 0],
                "legs": [
                    {
                        "name": "x",
                        "duration": 1,
                        "contacts": [{"kind": "ve", "moving": "peg/v7", "fixed": "left/e2"}],
                        "target": [0, 0, 0],
                    }
                ],
            }
        ),
        encoding="utf-8",
    )
    rc = main(["generate", "--motion", str(bad), "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "m.json: legs[0] (x).contacts[0].moving: unknown feature name 'peg/v7'" in err
    assert not (tmp_path / "o").exists()
    assert main(["generate", "--motion", "no-such", "--out", str(tmp_path / "o")]) == 2
