"""Scene validation: every bad input raises InputError naming the file and the field."""

import copy
import json

import numpy as np
import pytest
from contacts_support import PEG_IN_HOLE

from apo_contacts.errors import InputError
from apo_contacts.scene import DEFAULT_TOLERANCES, load_scene


def write(tmp_path, data, name="scene.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def bad(tmp_path, data):
    p = write(tmp_path, data)
    with pytest.raises(InputError) as e:
        load_scene(p)
    assert e.value.source == str(p)
    assert str(e.value).startswith(f"{p}: ")
    return e.value


def changed(path, value):
    d = copy.deepcopy(PEG_IN_HOLE)
    obj = d
    for key in path[:-1]:
        obj = obj[key]
    obj[path[-1]] = value
    return d


def test_valid_scene_loads(tmp_path):
    s = load_scene(write(tmp_path, PEG_IN_HOLE))
    assert s.name == "peg-in-hole" and s.moving.name == "peg"
    assert [b.name for b in s.fixed] == ["left", "right", "floor"]
    np.testing.assert_array_equal(s.fixed[0].polygon, PEG_IN_HOLE["fixed"][0]["polygon"])


def test_missing_tolerances_take_defaults(tmp_path):
    d = copy.deepcopy(PEG_IN_HOLE)
    d["tolerances"] = {"ve": 0.002}
    s = load_scene(write(tmp_path, d))
    assert s.tolerances.ve == 0.002 and s.tolerances.vv == DEFAULT_TOLERANCES["vv"]


def test_unreadable_file(tmp_path):
    with pytest.raises(InputError) as e:
        load_scene(tmp_path / "missing.json")
    assert "missing.json" in str(e.value)


def test_malformed_json_names_line_and_column(tmp_path):
    e = bad(tmp_path, '{"name": "x",\n "moving": [1, 2,,]}')
    assert e.where.startswith("line 2 column") and "malformed JSON" in e.problem


def test_not_an_object(tmp_path):
    bad(tmp_path, "[1, 2, 3]")


def test_clockwise_polygon(tmp_path):
    cw = list(reversed(PEG_IN_HOLE["fixed"][1]["polygon"]))
    e = bad(tmp_path, changed(["fixed", 1, "polygon"], cw))
    assert e.where == "fixed[1].polygon" and "clockwise" in e.problem
    e = bad(tmp_path, changed(["moving", "polygon"], list(reversed(PEG_IN_HOLE["moving"]["polygon"]))))
    assert e.where == "moving.polygon" and "clockwise" in e.problem


def test_self_intersecting_polygon(tmp_path):
    bowtie = [[-0.01, 0.0], [0.01, 0.06], [0.01, 0.0], [-0.01, 0.06]]
    e = bad(tmp_path, changed(["moving", "polygon"], bowtie))
    assert e.where == "moving.polygon" and "not simple" in e.problem


def test_repeated_and_collinear_vertices(tmp_path):
    poly = PEG_IN_HOLE["moving"]["polygon"]
    e = bad(tmp_path, changed(["moving", "polygon"], poly + [poly[0]]))
    assert "repeated closing vertex" in e.problem
    e = bad(tmp_path, changed(["moving", "polygon"], [poly[0], [0.0, 0.0], *poly[1:]]))
    assert e.where == "moving.polygon[1]" and "collinear" in e.problem


@pytest.mark.parametrize("value", ["NaN", "Infinity", '"0.1"', "true", "null"])
def test_non_finite_or_non_numeric_coordinate(tmp_path, value):
    text = json.dumps(PEG_IN_HOLE).replace("[0.01, 0.06]", f"[0.01, {value}]", 1)
    e = bad(tmp_path, text)
    assert e.where == "moving.polygon[2]"


def test_too_few_vertices_and_bad_vertex_shape(tmp_path):
    e = bad(tmp_path, changed(["fixed", 0, "polygon"], [[0, 0], [1, 0]]))
    assert e.where == "fixed[0].polygon"
    e = bad(tmp_path, changed(["fixed", 2, "polygon", 1], [0.1, -0.08, 0.0]))
    assert e.where == "fixed[2].polygon[1]"


def test_duplicate_and_bad_names(tmp_path):
    e = bad(tmp_path, changed(["fixed", 2, "name"], "left"))
    assert e.where == "fixed" and "'left'" in e.problem
    e = bad(tmp_path, changed(["fixed", 0, "name"], "peg"))
    assert "'peg'" in e.problem
    e = bad(tmp_path, changed(["fixed", 1, "name"], "a/b"))
    assert e.where == "fixed[1].name"
    e = bad(tmp_path, changed(["moving", "name"], ""))
    assert e.where == "moving.name"
    e = bad(tmp_path, changed(["name"], "x:y"))
    assert e.where == "name"


def test_overlapping_fixed_parts(tmp_path):
    # The right block pushed down 1 mm into the floor.
    moved = [[x, y - 0.001] for x, y in PEG_IN_HOLE["fixed"][1]["polygon"]]
    e = bad(tmp_path, changed(["fixed", 1, "polygon"], moved))
    assert e.where == "fixed[2]" and "overlaps" in e.problem and "'right'" in e.problem


def test_missing_parts_and_bad_tolerances(tmp_path):
    d = copy.deepcopy(PEG_IN_HOLE)
    del d["moving"]
    assert bad(tmp_path, d).where == "moving"
    assert bad(tmp_path, changed(["fixed"], [])).where == "fixed"
    assert bad(tmp_path, changed(["tolerances", "ve"], -1.0)).where == "tolerances.ve"
    assert bad(tmp_path, changed(["tolerances"], [1])).where == "tolerances"
    assert bad(tmp_path, changed(["thickness"], 0)).where == "thickness"
