"""Perturbed motions either generate a fully validated demo or raise InputError, never crash."""

import copy
import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_cspace.constraints import stack_constraints
from apo_cspace.synth import builtin_motion_path, generate, load_builtin, motion_from_json
from apo_cspace.synth.check import penetration

SCENE, _ = load_builtin("peg-in-hole")
TABLE = FeatureTable(SCENE)
with open(builtin_motion_path("peg-in-hole"), encoding="utf-8") as f:
    BASE = json.load(f)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    leg=st.integers(min_value=1, max_value=6),
    delta=st.tuples(*[st.floats(-0.01, 0.01, allow_nan=False)] * 2, st.floats(-0.3, 0.3, allow_nan=False)),
)
def test_perturbed_target(leg, delta):
    d = copy.deepcopy(BASE)
    target = d["legs"][leg]["target"]
    if isinstance(target, list):
        d["legs"][leg]["target"] = [a + b for a, b in zip(target, delta, strict=True)]
    else:
        d["legs"][leg]["target"] = {k: v + delta[2] for k, v in target.items()}
    motion = motion_from_json(d, TABLE, source="fuzz.json")
    try:
        demo = generate(SCENE, motion, 0, frames=40)
    except InputError as e:
        assert str(e).startswith("fuzz.json: legs[")
        return
    assert penetration(TABLE, demo.true_poses).max() < 1e-9
    for s in demo.true_segments:
        if s.contacts:
            g, _ = stack_constraints(TABLE, s.contacts, demo.true_poses[s.first : s.last + 1])
            assert np.abs(g).max() < 1e-9
