"""Small numeric kernels of the feature code give the values of the numpy forms they replace, bit for bit."""

import numpy as np
import pytest

from apo_cspace.features.base import EINSUM_MAX, dot_rows, trig, trig_rows


@pytest.mark.parametrize("n", [1, 2, EINSUM_MAX, EINSUM_MAX + 1, 721])
@pytest.mark.parametrize("rows", [1, 2, 3])
def test_trig_rows_is_einsum_bitwise(n, rows):
    rng = np.random.default_rng(n * 10 + rows)
    tr = trig(rng.uniform(-4, 4, n))
    coef = rng.normal(size=(rows, 3, 2)) * rng.integers(0, 2, size=(rows, 3, 1))  # some zero terms
    got = trig_rows(tr, coef)
    want = np.einsum("nj,rjk->nrk", tr, coef)
    assert got.shape == want.shape
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("n", [1, EINSUM_MAX, EINSUM_MAX + 1, 2881])
def test_dot_rows_is_einsum_bitwise(n):
    rng = np.random.default_rng(n)
    e, t = rng.normal(size=(n, 3, 2)), rng.normal(size=(n, 2))
    np.testing.assert_array_equal(dot_rows(e, t), np.einsum("nrk,nk->nr", e, t))


def test_margin_at_is_margin_on_bitwise():
    """The one-pose margin on Python floats gives margin_on's value on every kind of feature."""
    from itertools import combinations

    from apo_contacts.features import FeatureTable
    from apo_cspace.features import InfeasibleContactSet, feature_for
    from apo_cspace.synth import generate, load_builtin

    scene, motion = load_builtin("peg-in-hole")
    table = FeatureTable(scene)
    contacts = sorted({c for seg in generate(scene, motion, rng=0).true_segments for c in seg.contacts}, key=str)
    rng = np.random.default_rng(0)
    kinds = set()
    for r in (1, 2, 3):
        for cs in combinations(contacts, r):
            try:
                feat = feature_for(table, cs)
            except InfeasibleContactSet:
                continue
            q = rng.normal(0, 0.05, (20, 3)) * [1, 1, 20]
            q[:3] = feat.project(q[:3])  # on the feature, and a few far off it
            for pose in q:  # one pose at a time, as margin_at is used (a product over more rounds otherwise)
                want = feat.margin_on(pose)[0]
                assert feat.margin_at(pose) == want or (np.isnan(want) and np.isnan(feat.margin_at(pose)))
            kinds.add(feat.kind)
    assert {"vertex", "facet-ve", "facet-ev", "edge-class0"} <= kinds, kinds
