"""The theta root finder behind c-space vertices: sign changes, double roots, two roots in one cell."""

import numpy as np
import pytest

from apo_cspace.features.roots import bracketed_roots, tangent_roots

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
