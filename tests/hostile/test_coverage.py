"""A live model of part of a demonstration says so (coverage.py), and the executor refuses it."""

import json

import numpy as np

from apo_contacts.features import FeatureTable
from apo_cspace.coverage import coverage
from apo_cspace.synth import generate, load_builtin
from apo_execution.execute import execute
from apo_execution.modelio import model_from_json


def test_whole_demonstration_is_whole():
    t = np.arange(64) * 0.13
    assert coverage(t, list(range(64)), set(np.round(t, 6)), end_t=t[-1]) == {"observations": 64, "expected": 64}


def test_missing_observations_show_from_each_kind_of_evidence():
    t = np.arange(24) * 0.13
    idx = list(range(24))
    assert coverage(t, idx, set(np.round(np.arange(39) * 0.13, 6)))["expected"] == 39  # tracker went on
    assert coverage(t, idx, (), end_t=63 * 0.13)["expected"] == 64  # the announced end
    gap = [i for i in range(30) if i not in range(10, 16)]
    assert coverage(np.arange(24) * 0.1, gap)["expected"] == 30  # a gap in the indices


def test_executor_refuses_a_partial_model_unless_asked():
    from apo_cspace.model import ModelParams, build_model
    from apo_execution.config import ExecConfig

    scene, motion = load_builtin("peg-in-hole")
    demo = generate(scene, motion, rng=1)
    n = 40
    m = build_model(scene, demo.t[:n], demo.observed[:n], ModelParams.for_scene(scene, None)).to_json()
    m["coverage"] = coverage(demo.t[:n], list(range(n)), set(np.round(demo.t, 6)))
    assert m["coverage"] == {"observations": n, "expected": len(demo.t)}
    path = model_from_json(json.loads(json.dumps(m)), "m", FeatureTable(scene))
    res, _ = execute(scene, path)
    assert res["refused"] and res["moved"] is False and "partial model" in res["reason"]
    res, _ = execute(scene, path, ExecConfig(allow_partial=True))
    assert not res["refused"]
