"""The contacts benchmark runs (tiny sizes) and its scenes are valid; no timing asserted."""

import argparse

import numpy as np

from apo_contacts import bench_contacts as bc
from apo_contacts.collision import penetration_depth
from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json


def test_rounded_scenes_are_valid_and_sized():
    for n in (8, 16, 32):
        t = FeatureTable(scene_from_json(bc.scene_data(n)))
        assert len(t.mv) == n
        assert all(len(b.polygon) == n for b in t.scene.fixed[:2])
        # the peg fits in the hole: the centred, upright peg at the bottom touches nothing
        assert penetration_depth(t, [[0.0, -0.05 + 1e-4, 0.0]])[0] == 0.0


def test_run_rows_and_cli(capsys):
    rows = bc.run(frames=(5,), repeats=1, sizes=(None, 8))
    assert len(rows) == 2 * len(bc.FUNCTIONS)
    assert {r["function"] for r in rows} == set(bc.FUNCTIONS)
    assert all(np.isfinite(r["median_us_per_pose"]) and r["median_us_per_pose"] > 0 for r in rows)
    parser = argparse.ArgumentParser()
    bc.register(parser)
    args = parser.parse_args(["--frames", "3", "--repeats", "1"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert out.startswith("machine:") and "detect_pairs" in out and "penetration_depth" in out
