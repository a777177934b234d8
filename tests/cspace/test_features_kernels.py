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
