"""Inputs that used to make ``apo model`` run for minutes, and the probability fields."""

import math

import numpy as np
import pytest

from apo_cspace.model import ModelParams, build_model
from apo_cspace.synth import generate, load_builtin


@pytest.mark.parametrize("estimator", ["select", "hmm"])
def test_wrapped_theta_gives_the_model_of_the_unwrapped_log(estimator):
    """theta wrapped into [0, 2 pi) (a 2 pi jump wherever it crosses 0) is one continuous log."""
    scene, motion = load_builtin("chamfered-slot")
    demo = generate(scene, motion, np.random.default_rng(0), sigma_xy=0.0005, sigma_theta=math.radians(0.3),
                    frames=64, outliers=0.02)
    wrapped = demo.observed.copy()
    wrapped[:, 2] = np.mod(wrapped[:, 2], 2 * np.pi)
    assert np.any(np.abs(np.diff(wrapped[:, 2])) > np.pi)
    params = ModelParams.for_scene(scene, estimator=estimator)
    plain = build_model(scene, demo.t, np.column_stack([wrapped[:, :2], np.unwrap(wrapped[:, 2])]), params)
    model = build_model(scene, demo.t, wrapped, params)
    assert [s.state for s in model.segments] == [s.state for s in plain.segments]
    assert np.all(np.abs(np.diff(model.path[:, 3])) < 0.5)  # no 2 pi jump in the path
    assert np.allclose(model.corrected, plain.corrected, atol=1e-9)


def test_hmm_model_json_has_calibrated_style_fields():
    """p_state, alternatives and confidence as formats.md defines them."""
    scene, motion = load_builtin("peg-in-hole")
    demo = generate(scene, motion, np.random.default_rng(3), sigma_xy=0.0005, sigma_theta=math.radians(0.3), frames=64)
    data = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, estimator="hmm")).to_json()
    for o in data["observations"]:
        assert 0.0 <= o["p_state"] <= 1.0
        ps = [a["p"] for a in o["alternatives"]]
        assert ps == sorted(ps, reverse=True) and sum(ps) <= 1.0 - o["p_state"] + 1e-6
        own = data["segments"][o["segment"]]["contacts"]
        assert all(a["contacts"] != own for a in o["alternatives"])
    for s in data["segments"]:
        assert 0.0 <= s["confidence"] <= 1.0
