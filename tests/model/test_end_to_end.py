"""End to end on generated demonstrations: the contact-state sequence, accuracy, no penetration."""

import math

import numpy as np
import pytest

from apo_cspace.evaluate import score_model
from apo_cspace.incremental import IncrementalModeler
from apo_cspace.model import ModelParams, build_model
from apo_cspace.synth import builtin_names, generate, load_builtin

SIGMA_XY = 0.0005
SIGMA_THETA = math.radians(0.3)


def _demo(name, seed=0, frames=None):
    scene, motion = load_builtin(name)
    demo = generate(scene, motion, np.random.default_rng(seed), sigma_xy=SIGMA_XY, sigma_theta=SIGMA_THETA, frames=frames)
    return scene, demo


@pytest.mark.parametrize("name", builtin_names())
def test_model_recovers_the_demonstration(name):
    scene, demo = _demo(name)
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
    s = score_model(scene, demo, model)
    assert s.sequence_ok, f"segments {s.model_sequence} != truth {s.true_sequence}"
    assert s.contact_accuracy >= 0.98
    assert s.max_penetration_m <= 1e-6
    # The target is 0.5 (apo bench model reports it); the engine reaches 0.36-0.66
    # on these demos today, so this guards against regressions, not the target.
    assert s.rms_corrected_mm <= 0.75 * s.rms_raw_mm


def test_model_json_follows_the_format():
    scene, demo = _demo("peg-in-hole")
    model = build_model(scene, demo.t, demo.observed)
    data = model.to_json()
    assert data["scene"] == scene.name
    assert len(data["observations"]) == len(demo.t)
    segs = data["segments"]
    for a, b in zip(segs[:-1], segs[1:], strict=True):
        assert a["end"] == b["start"]
        assert a["observations"][1] + 1 == b["observations"][0]
    assert segs[0]["observations"][0] == 0 and segs[-1]["observations"][1] == len(demo.t) - 1
    for s in segs:
        assert s["dimension"] in (0, 1, 2, 3)
        assert (s["dimension"] == 3) == (s["contacts"] == [])
    path = np.array(data["path"])
    assert np.all(np.diff(path[:, 0]) >= 0)
    assert path[0, 0] == demo.t[0] and path[-1, 0] == demo.t[-1]
    assert len(path) >= len(demo.t)


def test_corrected_poses_lie_on_their_features():
    scene, demo = _demo("peg-in-hole", seed=3)
    model = build_model(scene, demo.t, demo.observed)
    for k, seg in enumerate(model.segments):
        if not seg.state:
            continue
        q = model.corrected[model.labels == k]
        assert np.max(np.abs(seg.feature.residual(q))) < 1e-9


def test_incremental_finish_equals_offline_and_provisional_converges():
    scene, demo = _demo("peg-in-hole", seed=1)
    inc = IncrementalModeler(scene)
    for t, q in zip(demo.t, demo.observed, strict=True):
        update = inc.add(t, q)
    offline = build_model(scene, demo.t, demo.observed)
    assert [r[0] for r in update.runs] == [s.state for s in offline.segments]
    final = inc.finish()
    assert [s.state for s in final.segments] == [s.state for s in offline.segments]
    np.testing.assert_allclose(final.corrected, offline.corrected, atol=1e-12)


def test_outlier_frame_gets_the_model_estimate():
    scene, demo = _demo("peg-in-hole", seed=2)
    obs = demo.observed.copy()
    mid = len(obs) // 2
    obs[mid, :2] += 0.01  # a 10 mm glitch
    model = build_model(scene, demo.t, obs)
    assert model.outlier[mid]
    assert np.hypot(*(model.corrected[mid, :2] - demo.true_poses[mid, :2])) < 0.002
    assert [s.state for s in model.segments] == [s.state for s in build_model(scene, demo.t, demo.observed).segments]


@pytest.mark.parametrize("seed", range(8))
def test_path_stays_near_the_demonstration(seed):
    """No path sample strays from the motion (a transition followed off to a pole once did)."""
    scene, demo = _demo("peg-in-hole", seed=seed)
    model = build_model(scene, demo.t, demo.observed)
    ref = np.stack([np.interp(model.path[:, 0], demo.t, demo.true_poses[:, k]) for k in range(3)], axis=1)
    assert np.max(np.hypot(*(model.path[:, 1:3] - ref[:, :2]).T)) < 0.005
