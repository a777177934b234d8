"""Small numeric kernels of the feature code give the values of the numpy forms they replace (bit for bit, the fixed-theta solve to rounding)."""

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


@pytest.mark.parametrize("rows", [2, 3, 4])
@pytest.mark.parametrize("rank", [1, 2])
def test_fixed_theta_solve_is_the_pseudo_inverse(rows, rank):
    """_solve_rows_at (floats, a pair of rows by Cramer's rule) against numpy's least-norm least
    squares on random consistent systems of rank 2 and of rank 1 (parallel rows, e.g. an ee
    contact's offset and a ve on the same edge); an inconsistent one shows its residual."""
    from apo_cspace.features.edges import eval_rows
    from apo_cspace.features.factory import _solve_rows_at

    rng = np.random.default_rng(rows * 10 + rank)
    for _ in range(50):
        theta = float(rng.uniform(-np.pi, np.pi))
        coef_n = rng.normal(size=(rows, 3, 2))
        if rank == 1:  # every row's normal a multiple of the first one's, at every theta
            coef_n = coef_n[:1] * rng.normal(size=(rows, 1, 1))
        coef_k = rng.normal(size=(rows, 3))
        n, d = (a[0] for a in eval_rows(coef_n, coef_k, np.array([theta])))
        t_true = rng.normal(size=2)
        shift = n @ t_true - d  # make the system consistent at theta through the constant terms
        coef_k[:, 0] += shift
        n, d = (a[0] for a in eval_rows(coef_n, coef_k, np.array([theta])))
        t, res, got_rank = _solve_rows_at(coef_n.tolist(), coef_k.tolist(), theta)
        assert got_rank == rank
        assert res < 1e-9
        np.testing.assert_allclose(t, np.linalg.pinv(n) @ d, atol=1e-9)
        coef_k[0, 0] += 1e-3 if rows > rank else 0.0
        if rows > rank:
            assert _solve_rows_at(coef_n.tolist(), coef_k.tolist(), theta)[1] > 1e-6
