"""The features against the synthetic generator's ground truth: every true pose lies on its true feature."""

import numpy as np
import pytest

from apo_contacts.features import FeatureTable
from apo_cspace.features import FeatureCache

synth = pytest.importorskip("apo_cspace.synth")


@pytest.mark.parametrize("name", synth.builtin_names() if hasattr(synth, "builtin_names") else [])
def test_true_poses_lie_on_their_true_features(name):
    scene, motion = synth.load_builtin(name)
    demo = synth.generate(scene, motion, rng=0)
    table = FeatureTable(scene)
    cache = FeatureCache(table)
    for cs in set(demo.true_contacts):
        idx = [i for i, c in enumerate(demo.true_contacts) if c == cs]
        q = demo.true_poses[idx]
        feat = cache.get(cs)
        assert feat.dimension == 3 - min(3, sum({"ve": 1, "ev": 1, "vv": 2, "ee": 2}[c.kind] for c in cs))
        assert np.max(np.abs(feat.residual(q)), initial=0.0) < 1e-7, (name, cs)
        assert np.all(feat.validity(q) > -1e-7), (name, cs, feat.validity(q).min())
        assert np.max(np.abs(feat.project(q) - q)) < 1e-6, (name, cs)
