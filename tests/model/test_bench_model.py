"""The model bench's scores: runs of 3 frames, calibration, frames clear of transitions, and
one small bench run end to end (figures are printed, never asserted as speeds)."""

import numpy as np

from apo_contacts.cli import main
from apo_contacts.contacts import Contact
from apo_cspace.evaluate import calibration, clear_of_transitions, long_runs, score_model
from apo_cspace.model import ModelParams, build_model
from apo_cspace.synth.physical import simulated_demo

A = frozenset({Contact("ve", "peg/v0", "left/e2")})
B = frozenset()


def test_long_runs_drop_short_runs_and_merge_neighbours():
    assert long_runs([B, B, B, A, B, B, B, A, A, A]) == [B, A]  # the single A is a glitch
    assert long_runs([B, B, A, A, A]) == [A]
    assert long_runs([]) == []


def test_calibration_error():
    p = np.array([0.8] * 10 + [0.3] * 10)
    right = np.array([1] * 8 + [0] * 2 + [1] * 3 + [0] * 7, dtype=bool)
    assert calibration(p, right) < 1e-12  # 80 % right at 0.8, 30 % at 0.3
    assert abs(calibration(np.ones(4), np.array([1, 0, 1, 0], dtype=bool)) - 0.5) < 1e-12
    assert np.isnan(calibration([], []))


def test_clear_frames_exclude_changes_and_their_neighbours():
    demo = simulated_demo("apex-corner", 0, 64, 0.5)
    clear = clear_of_transitions(demo, 0.05)
    truth = demo.true_contacts
    for i in range(1, len(truth)):
        if truth[i] != truth[i - 1]:
            assert not clear[i] and not clear[i - 1]
    assert clear.sum() > 20 and np.all(demo.transition_distance[clear] > demo.sigma_xy)


def test_score_of_a_model_on_a_simulated_demo():
    demo = simulated_demo("apex-corner", 0, 64, 0.2)
    model = build_model(demo.scene, demo.t, demo.observed, ModelParams.for_scene(demo.scene))
    s = score_model(demo.scene, demo, model)
    assert 0.0 <= s.clear_accuracy <= 1.0 and s.clear_frames > 0
    assert 0 <= s.false_contacts <= s.free_frames
    assert s.pos_ratio > 0 and s.theta_ratio > 0 and len(s.right) == 64


def test_bench_runs_a_small_cell(capsys):
    rc = main(["bench", "model", "--generator", "simulated", "--split", "heldout", "--scenes", "apex-corner",
               "--frames", "64", "--sigmas", "0.5", "--cells"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "simulated, heldout seeds (1000..1000)" in out and "apex-corner 64 0.5mm" in out
    assert "all scenes, sigma 0.5 mm" in out and "machine:" in out


def test_frame_lines_show_truth_beside_the_model():
    from apo_cspace.evaluate import frame_lines

    demo = simulated_demo("apex-corner", 0, 64, 0.5)
    model = build_model(demo.scene, demo.t, demo.observed, ModelParams.for_scene(demo.scene))
    lines = frame_lines(demo.scene, demo, model)
    assert len(lines) == 64 and " | " in lines[0] and "free" in lines[0]
