"""features.batch: stacked projections equal the per-feature ones (select.py's choice per class)."""

import numpy as np
import pytest

from apo_contacts.detect import detect_pairs
from apo_contacts.features import FeatureTable
from apo_cspace.features import FeatureCache, InfeasibleContactSet
from apo_cspace.features.batch import _gauss_newton, project_many
from apo_cspace.nearest import ITERATIONS, nearest
from apo_cspace.select import candidate_sets

synth = pytest.importorskip("apo_cspace.synth")


def _one_by_one(feat, q):
    out = nearest(feat, q) if feat.dimension == 1 else feat.project(q)
    return out, feat.margin_on(out)


@pytest.mark.parametrize("name", ["peg-in-hole", "chamfered-slot", "corner-pivot"])
def test_stacked_projections_equal_per_feature_ones(name):
    scene, motion = synth.load_builtin(name)
    demo = synth.generate(scene, motion, rng=3, frames=64)
    table = FeatureTable(scene)
    cache = FeatureCache(table)
    sets = set()
    for pairs in detect_pairs(table, demo.observed, scene.tolerances):
        sets |= candidate_sets(pairs, table)
    feats = [cache.get(frozenset())]
    for cs in sorted(sets, key=sorted):
        try:
            feats.append(cache.get(cs))
        except InfeasibleContactSet:
            pass
    kinds = {type(f).__name__ for f in feats}
    assert {"Facet", "ThetaEdge", "FreeSpace"} <= kinds, kinds
    rng = np.random.default_rng(1)
    owner = np.sort(rng.integers(0, len(feats), 6 * len(feats)))
    q = demo.observed[rng.integers(0, len(demo.observed), len(owner))]
    q = q + rng.normal(0, [2e-3, 2e-3, 0.02], q.shape)
    got, margin = project_many(feats, q, owner)
    for s, f in enumerate(feats):
        rows = owner == s
        if not rows.any():
            continue
        want, want_margin = _one_by_one(f, q[rows])
        np.testing.assert_allclose(got[rows], want, rtol=0, atol=1e-12, err_msg=repr(f))
        np.testing.assert_allclose(margin[rows], want_margin, rtol=0, atol=1e-12, err_msg=repr(f))


def test_gauss_newton_stops_per_feature():
    """A feature stops once its own largest step is tiny, as nearest.py stops for one feature."""
    steps = np.array([1e-12, 1e-12, 0.5, 0.5])  # feature 0 converged at once, feature 1 never
    u = _gauss_newton(lambda u: steps, np.zeros(4), np.array([0, 0, 1, 1]), 2)
    np.testing.assert_array_equal(u, [1e-12, 1e-12, 0.5 * ITERATIONS, 0.5 * ITERATIONS])
