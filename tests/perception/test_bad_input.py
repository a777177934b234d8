"""Bad bags: one-line error, exit 2, frames before the damage still tracked, no half output."""

import shutil

import pytest

from apo_contacts.cli import main
from apo_contacts.errors import InputError
from apo_perception.bagio import StereoBag


def _scene_file(tmp_path, scene):
    import json

    p = tmp_path / "scene.json"
    p.write_text(json.dumps(scene.to_json()))
    return p


@pytest.mark.parametrize("damage", ["truncated", "corrupt"])
def test_damaged_bag_tracks_frames_before_damage(short_bag, tmp_path, capsys, damage):
    path, scene, _ = short_bag
    cut = tmp_path / "cut"
    shutil.copytree(path, cut)
    mcap = next(cut.glob("*.mcap"))
    from mcap.reader import make_reader

    with open(mcap, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) >= 2
    mid = chunks[len(chunks) // 2]
    data = mcap.read_bytes()
    cut_at = mid.chunk_start_offset + mid.chunk_length // 2
    if damage == "truncated":
        mcap.write_bytes(data[:cut_at])  # cut inside a middle chunk
    else:  # garbage inside a middle chunk's compressed data
        mcap.write_bytes(data[:cut_at] + bytes(range(256)) * 64 + data[cut_at + 256 * 64 :])
    out = tmp_path / "obs.csv"
    argv = ["track", "--bag", str(cut), "--scene", str(_scene_file(tmp_path, scene)), "-o", str(out), "-q"]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and not out.exists()  # refused, nothing written
    assert len(err) == 1 and str(cut) in err[0] and ("truncated" in err[0] or "corrupt" in err[0])
    assert main([*argv, "--allow-damaged"]) == 0  # asked for: the frames before the damage
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("apo track: warning:")
    rows = out.read_text().splitlines()
    assert rows[0].startswith("t,x,y,theta")
    assert 2 <= len(rows) - 1 < 10  # some frames before the cut, not all
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]


def test_not_a_bag_and_missing_topics(short_bag, tmp_path, capsys):
    path, scene, _ = short_bag
    scene_file = _scene_file(tmp_path, scene)
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk_0.mcap").write_bytes(b"this is not an mcap file at all")
    out = tmp_path / "o.csv"
    assert main(["track", "--bag", str(junk), "--scene", str(scene_file), "-o", str(out)]) == 2
    assert "junk" in capsys.readouterr().err
    assert main(["track", "--bag", str(tmp_path / "nope"), "--scene", str(scene_file), "-o", str(out)]) == 2
    assert not out.exists()


def test_bag_without_images_is_an_input_error(tmp_path):
    from apo_perception import bagio

    w = bagio.StereoBagWriter(tmp_path / "empty")
    w.write(bagio.SCENE, bagio.STRING, 0.0, bagio.typestore().types[bagio.STRING](data="{}"))
    path = w.close()
    with pytest.raises(InputError, match="no topic stereo/left/image_raw"):
        list(StereoBag(path).frames())
