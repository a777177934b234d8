"""Bad motion files raise InputError naming the file and the leg."""

import copy
import json

import numpy as np
import pytest

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_cspace.synth import builtin_motion_path, generate, load_builtin, load_motion, motion_from_json


@pytest.fixture(scope="module")
def base():
    scene, _ = load_builtin("peg-in-hole")
    with open(builtin_motion_path("peg-in-hole"), encoding="utf-8") as f:
        return scene, json.load(f)


def run(scene, data):
    motion = motion_from_json(data, FeatureTable(scene), source="bad.json")
    return generate(scene, motion, 0)


def expect(scene, data, *words):
    with pytest.raises(InputError) as e:
        run(scene, data)
    msg = str(e.value)
    assert msg.startswith("bad.json: ")
    for w in words:
        assert w in msg, msg
    return msg


def test_malformed_file(tmp_path, base):
    scene, _ = base
    p = tmp_path / "m.json"
    p.write_text('{"legs": [', encoding="utf-8")
    with pytest.raises(InputError, match="malformed JSON"):
        load_motion(p, FeatureTable(scene))
    with pytest.raises(InputError, match="cannot read"):
        load_motion(tmp_path / "missing.json", FeatureTable(scene))


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d.pop("start"), ["start", "pose"]),
        (lambda d: d["legs"][1].update(duration=0), ["legs[1] (slide-on-top).duration"]),
        (lambda d: d["legs"][1]["contacts"][0].update(fixed="left/e9"), ["legs[1]", "unknown feature name 'left/e9'"]),
        (lambda d: d["legs"][1]["contacts"][0].update(moving="peg/e0"), ["is not a moving vertex"]),
        (lambda d: d["legs"][1]["contacts"][0].update(kind="xx"), ["unknown contact kind"]),
        (lambda d: d["legs"][1]["contacts"][0].update(fixed="left/e1", moving="peg/v0"), []),  # fine name, wrong place
        (lambda d: d["legs"][1]["contacts"][0].update(fixed="left/e0"), ["seam"]),
        (
            lambda d: d["legs"][-1]["contacts"].append({"kind": "ve", "moving": "peg/v0", "fixed": "floor/e2"}),
            ["legs[6] (seat-in-corner)", "not a reduced contact set"],
        ),
        (lambda d: d["legs"][1].update(until={"made": {"kind": "vv", "moving": "peg/v0", "fixed": "left/v2"}}), ["vv"]),
        (lambda d: d["legs"][0].update(free="nope"), ["legs[0] (approach).free"]),
        (lambda d: d["legs"][2].pop("target"), ["legs[2] (slide-over-corner).target"]),
    ],
)
def test_bad_fields(base, edit, words):
    scene, data = base
    d = copy.deepcopy(data)
    edit(d)
    msg = expect(scene, d, *words)
    if not words:
        assert "legs[1]" in msg


def test_penetrating_free_leg(base):
    scene, data = base
    d = copy.deepcopy(data)
    d["legs"] = [{"name": "through", "duration": 1.0, "free": [[-0.05, -0.02, 0.0]]}]
    expect(scene, d, "legs[0] (through)", "penetrates")


def test_contacts_not_holding_at_start(base):
    scene, data = base
    d = copy.deepcopy(data)
    del d["legs"][1]  # slide-over-corner now starts where BL first touched the top, far from the corner
    expect(scene, d, "legs[1] (slide-over-corner)", "do not hold")


def test_stop_never_met(base):
    scene, data = base
    d = copy.deepcopy(data)
    d["legs"][0]["free"] = [[-0.05, 0.03, 0.15]]  # never comes down to the block
    expect(scene, d, "legs[0] (approach).until", "never met")


def test_contact_leaves_extent_before_stop(base):
    scene, data = base
    d = copy.deepcopy(data)
    d["legs"][1]["until"] = "target"  # slide over the corner while declaring the vertex on the top edge
    expect(scene, d, "legs[1] (slide-on-top)", "reaches the end of its extent")


def test_infeasible_contact_set(base):
    scene, data = base
    d = copy.deepcopy(data)
    # the same vertex on the block top and on the hole floor: contacts that cannot hold together
    d["legs"][1]["contacts"].append({"kind": "ve", "moving": "peg/v0", "fixed": "floor/e2"})
    expect(scene, d, "legs[1] (slide-on-top)", "do not hold")


def test_declared_contact_set_differs_from_geometry(base):
    scene, data = base
    d = copy.deepcopy(data)
    # keep only the ev contact for the last leg although the peg is also on the right wall
    d["legs"][3]["contacts"] = [{"kind": "ev", "moving": "peg/e3", "fixed": "left/v2"}]
    d["legs"][3]["until"] = "target"
    d["legs"][3]["target"] = [0.02, -0.03, 0.1]
    d["legs"] = d["legs"][:4]
    expect(scene, d, "legs[3] (two-point-insert)", "penetrates")


def test_made_outside_extent(base):
    scene, data = base
    d = copy.deepcopy(data)
    # BR crosses the line of the right wall above the hole: not a real contact
    d["legs"] = [
        {
            "name": "high",
            "duration": 1.0,
            "free": [[0.03, 0.05, 0.15]],
            "until": {"made": {"kind": "ve", "moving": "peg/v1", "fixed": "right/e3"}},
        }
    ]
    expect(scene, d, "legs[0] (high).until", "outside its extent")


def test_good_motion_still_generates(base):
    scene, data = base
    demo = run(scene, copy.deepcopy(data))
    assert len(demo.t) == 64 and np.isfinite(demo.observed).all()
