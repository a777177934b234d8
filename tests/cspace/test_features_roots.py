"""The theta root finder behind c-space vertices: sign changes, double roots, two roots in one cell."""

import numpy as np
import pytest

from apo_cspace.features.roots import WALK_MAX, _sign_change_left, bracketed_roots, dyadic_bisect, tangent_roots

GRID = np.linspace(-np.pi, np.pi, 721)


def _all_roots(f):
    fg = f(GRID)
    return np.sort(np.r_[bracketed_roots(f, GRID, fg), tangent_roots(f, GRID, fg)])


def test_simple_roots():
    roots = _all_roots(lambda t: np.sin(t) - 0.3)
    assert roots == pytest.approx([np.arcsin(0.3), np.pi - np.arcsin(0.3)], abs=1e-13)


def test_double_root_without_sign_change():
    roots = _all_roots(lambda t: 1 - np.cos(t - 0.4))  # touches zero at 0.4
    assert len(roots) == 1 and roots[0] == pytest.approx(0.4, abs=1e-7)


def test_two_roots_inside_one_grid_cell():
    a, b = 0.2001, 0.2041  # 0.004 apart, the grid cell is 0.0087
    roots = _all_roots(lambda t: (t - a) * (t - b))
    assert roots == pytest.approx([a, b], abs=1e-12)


def _stepwise(g, a, b, ga, gb, go_left, steps):
    for _ in range(steps):
        mid = 0.5 * (a + b)
        gm = g(mid)
        left = go_left(gm, ga, gb)
        b, gb = np.where(left, mid, b), np.where(left, gm, gb)
        a, ga = np.where(left, a, mid), np.where(left, ga, gm)
    return a, b, ga, gb


@pytest.mark.parametrize("steps", [1, 5, 7, 20, 32])
def test_dyadic_bisect_replays_stepwise_bisection_exactly(steps):
    """Batched bisection visits the same midpoints and keeps the same brackets, bit for bit,
    also where a bracket holds several sign changes."""
    def g(x):
        return np.sin(37.0 * x) * np.cos(5.0 * x) + 0.1

    a = np.array([-3.0, -1.0, 0.2, 1.0])
    b = np.array([-2.0, 1.0, 0.21, 3.0])
    want = _stepwise(g, a, b, g(a), g(b), _sign_change_left, steps)
    got = dyadic_bisect(g, a, b, g(a), g(b), _sign_change_left, steps)
    for w, x in zip(want, got, strict=True):
        np.testing.assert_array_equal(x, w)


@pytest.mark.parametrize("n", [1, WALK_MAX, WALK_MAX + 1, 40])
def test_dyadic_bisect_replays_stepwise_on_few_and_many_brackets(n):
    """Few brackets walk their trees in Python, more descend with numpy: both replay the steps."""
    def g(x):
        return np.sin(37.0 * x) * np.cos(5.0 * x) + 0.1

    a = np.linspace(-3.0, 2.0, n)
    b = a + np.linspace(0.01, 1.0, n)
    want = _stepwise(g, a, b, g(a), g(b), _sign_change_left, 20)
    got = dyadic_bisect(g, a, b, g(a), g(b), _sign_change_left, 20)
    for w, x in zip(want, got, strict=True):
        np.testing.assert_array_equal(x, w)
