"""The physically simulated generator: poses never penetrate, contacts come from the geometry,
guarded approaches slow down, the seed reproduces the demonstration."""

import json

import numpy as np
import pytest

from apo_contacts.cli import main
from apo_contacts.collision import clearance, penetration_depth
from apo_contacts.contacts import Contact
from apo_contacts.detect import true_contacts
from apo_contacts.features import FeatureTable
from apo_cspace.synth.contactsim import ContactSim
from apo_cspace.synth.physical import simulated_demo, simulated_demos
from apo_cspace.synth.scenarios import SCENES, peg_in_hole_scene
from apo_cspace.synth.seeds import split_seeds


@pytest.fixture(scope="module")
def demos():
    return {name: simulated_demo(name, 0, 64, 0.5) for name in SCENES}


def test_poses_never_penetrate(demos):
    for demo in demos.values():
        table = FeatureTable(demo.scene)
        grid_poses = demo.fine[1]
        assert penetration_depth(table, grid_poses).max() <= 1e-9, demo.scene.name


def _line(a, b, n):
    s = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - s) * np.asarray(a, float) + s * np.asarray(b, float)


def test_hovering_in_a_clearance_touches_nothing_and_pressing_makes_contact():
    scene = peg_in_hole_scene(4e-4)  # 0.4 mm each side
    sim = ContactSim(scene)
    table = FeatureTable(scene)
    hover = _line([0.0, 0.02, 0.0], [0.0001, -0.045, 0.0], 400)  # down the middle, 0.3 mm from the right wall
    poses = sim.follow(hover)
    assert np.array_equal(poses, hover)  # nothing was in the way: the part followed the hand
    assert all(not c for c in true_contacts(table, poses))
    assert clearance(table, poses).min() > 2e-4
    press = np.vstack([hover, _line(hover[-1], [0.0015, -0.045, 0.0], 100)])  # 1.1 mm into the right wall
    poses = sim.follow(press)
    assert penetration_depth(table, poses).max() <= 1e-9
    assert abs(poses[-1, 0] - 4e-4) < 1e-12  # the part stops on the wall, the hand goes on
    assert true_contacts(table, poses[-1:])[0] == {Contact("ee", "peg/e1", "right/e3")}


@pytest.mark.parametrize(("frames", "least"), [(64, 4), (400, 20)])
def test_guarded_approach_slows_before_the_first_contact(frames, least):
    for name in ("peg-in-hole", "apex-corner"):
        demo = simulated_demo(name, 0, frames, 0.5)
        table = FeatureTable(demo.scene)
        first = next(i for i, c in enumerate(demo.true_contacts) if c)
        near = int(np.sum(clearance(table, demo.true_poses[:first]) < 0.002))
        assert near >= least, name  # the last 2 mm take many frames (by design 5-9 of 64, 30-55 of 400)


def test_seed_reproduces_and_changes_the_demonstration():
    a = simulated_demo("peg-in-hole", 2, 64, 0.2)
    b = simulated_demo("peg-in-hole", 2, 64, 0.2)
    c = simulated_demo("peg-in-hole", 4, 64, 0.2)
    assert np.array_equal(a.observed, b.observed) and np.array_equal(a.t, b.t)
    assert a.true_contacts == b.true_contacts
    assert not np.array_equal(a.true_poses, c.true_poses)
    assert a.corrupted and c.corrupted and a.outlier.sum() == b.outlier.sum() >= 1
    assert len(a.t) == 64 and np.all(np.diff(a.t) > 0)


def test_corrupted_demo_has_outliers_gaps_and_exact_frame_count():
    demo = simulated_demo("peg-in-hole", 1000, 64, 0.5)
    assert demo.corrupted and len(demo.t) == 64
    assert not simulated_demo("peg-in-hole", 1001, 64, 0.5).corrupted
    assert not simulated_demo("chamfered-hole", 1000, 64, 0.5).corrupted
    assert demo.outlier.sum() >= 1
    dt = np.diff(demo.t)
    assert dt.max() > 2.5 * np.median(dt)  # a dropped run shows as a gap in t
    err = np.hypot(*(demo.observed - demo.true_poses)[:, :2].T)
    assert err[demo.outlier].min() > 5 * demo.sigma_xy


def test_transition_distance_is_zero_at_changes_and_positive_elsewhere(demos):
    demo = demos["peg-in-hole"]
    d = demo.transition_distance
    assert d.shape == (len(demo.t),) and np.all(d >= 0)
    changes = [i for i in range(1, len(d)) if demo.true_contacts[i] != demo.true_contacts[i - 1]]
    assert changes
    assert d[0] > 0.01  # the start, free and far from any surface
    assert max(min(d[i - 1], d[i]) for i in changes) < 0.005


def test_splits_are_disjoint_and_simulated_demos_yields_each_cell():
    assert not set(split_seeds("tuning", 50)) & set(split_seeds("heldout", 50))
    got = list(simulated_demos("heldout", ["peg-in-hole"], frames=(64,), sigmas=(1.0,), n=1))
    assert len(got) == 1 and got[0].seed == 1000 and got[0].sigma_xy == 1e-3


def test_cli_generate_physics(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["generate", "--physics", "peg-in-hole", "--seed", "2", "--frames", "64", "--sigma-mm", "0.2",
                 "--out", str(out)]) == 0
    truth = json.loads((out / "truth.json").read_text(encoding="utf-8"))
    assert truth["source"] == "simulated" and len(truth["frames"]) == 64
    assert all("transition_distance" in f for f in truth["frames"])
    assert main(["generate", "--physics", "nowhere", "--out", str(tmp_path / "x")]) == 2
    assert "unknown simulated scene" in capsys.readouterr().err


def test_scenes_show_their_contact_classes(demos):
    def kinds(demo):
        return [sorted(c.kind for c in cs) for cs in demo.true_contacts]

    jam = demos["tilted-jam"]
    assert sum(len(cs) == 2 and not any(c.kind == "ee" for c in cs) for cs in jam.true_contacts) >= 3  # jammed at two points
    assert ["vv"] in kinds(demos["apex-corner"])
    for name in ("peg-in-hole", "chamfered-hole", "u-slot", "tilted-jam"):
        last = demos[name].true_contacts[-1]
        assert [c.kind for c in last] == ["ee"], name  # seated on the floor, off the wall
    assert not demos["u-slot"].true_contacts[0] and len(demos["u-slot"].scene.fixed) == 1
