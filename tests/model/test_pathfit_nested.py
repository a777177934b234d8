"""fit_pinned's nested solve (one QR per end condition) against one least-squares solve per candidate."""

import numpy as np
import pytest

from apo_cspace import pathfit
from apo_cspace.pathfit import _basis, _general_candidates, _nested_candidates, _rest_modes, fit_pinned

CASES = [  # (start pinned, end pinned, rest rule)
    (False, False, "auto"),
    (False, False, ("auto", False)),
    (False, False, (False, "auto")),
    (True, False, "auto"),
    (False, True, "auto"),
    (True, True, "auto"),
]


def _problem(rng, start_pinned, end_pinned, n):
    t = np.sort(rng.uniform(0.0, 1.0, n))
    u = np.cumsum(rng.normal(0.0, 0.3, (n, 3)), axis=0)
    pins = [rng.normal(0.0, 1.0, 3) if start_pinned else None, rng.normal(0.0, 1.0, 3) if end_pinned else None]
    hats = np.array([p if p is not None else np.zeros(3) for p in pins])
    b = _basis(t, 0.0, 1.0, 10)
    return b, u - b[:, :2] @ hats, [k for k in (0, 1) if pins[k] is None], hats, pins


@pytest.mark.parametrize("n", [1, 2, 3, 5, 9, 40])
@pytest.mark.parametrize("case", CASES)
def test_nested_solve_agrees_with_plain_least_squares(case, n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        b, rhs, ends, hats, pins = _problem(rng, case[0], case[1], n)
        max_terms = min(8, max(0, (n - 1) // 3))
        for mode in _rest_modes(case[2], pins):
            fast = _nested_candidates(b, rhs, ends, pins, mode, max_terms + sum(mode))
            plain = _general_candidates(b, rhs, ends, hats, pins, mode, max_terms)
            if sum(mode) > 1:  # both ends at rest: left to the general path
                assert fast is None
                continue
            assert fast is not None
            assert [(c[1], c[3], c[4], c[6]) for c in fast] == [(c[1], c[3], c[4], c[6]) for c in plain]
            for f, p in zip(fast, plain, strict=True):
                np.testing.assert_allclose(f[2], p[2], rtol=1e-8, atol=1e-10)
                np.testing.assert_allclose(f[5], p[5], rtol=1e-8, atol=1e-14)



def test_fit_pinned_chooses_as_with_one_solve_per_candidate(monkeypatch):
    rng = np.random.default_rng(7)
    runs = []
    for _ in range(40):
        n = int(rng.integers(4, 30))
        t = np.sort(rng.uniform(0.0, 1.0, n))
        s = t * t * (3 - 2 * t)  # an ease-in-out: rests at both ends
        u = np.stack([s, 0.3 * t, np.sin(3 * t)], axis=1) + rng.normal(0.0, 0.01, (n, 3))
        start = None if rng.random() < 0.6 else u[0]
        end = None if rng.random() < 0.6 else u[-1]
        noise = None if rng.random() < 0.5 else (np.full(3, 1e-4), 50)
        runs.append((t, u, start, end, noise))
    fast = [fit_pinned(t, u, 0.0, 1.0, start, end, noise=noise) for t, u, start, end, noise in runs]
    monkeypatch.setattr(pathfit, "_nested_candidates", lambda *args: None)
    for (t, u, start, end, noise), f in zip(runs, fast, strict=True):
        p = fit_pinned(t, u, 0.0, 1.0, start, end, noise=noise)
        assert (f.terms, f.rest, f.df) == (p.terms, p.rest, p.df)
        np.testing.assert_allclose(f.rss, p.rss, rtol=1e-8)
        np.testing.assert_allclose(f(np.linspace(0, 1, 21)), p(np.linspace(0, 1, 21)), atol=1e-10)

def test_two_rest_conditions_and_singular_designs_take_the_general_path():
    rng = np.random.default_rng(0)
    b, rhs, ends, hats, pins = _problem(rng, False, False, 12)
    assert _nested_candidates(b, rhs, ends, pins, (1, 1), 4) is None
    same = np.repeat(b[:1], 12, axis=0)  # every observation at one time
    assert _nested_candidates(same, rhs, ends, pins, (0, 0), 3) is None


def test_basis_matches_legvander():
    s = np.linspace(-0.2, 1.3, 31)
    for terms in range(9):
        c = np.clip(s, 0.0, 1.0)
        bubbles = np.polynomial.legendre.legvander(2 * c - 1, max(terms - 1, 0))[:, :terms]
        expected = np.column_stack([1 - c, c, (c * (1 - c))[:, None] * bubbles])
        np.testing.assert_array_equal(_basis(s, 0.0, 1.0, terms), expected)
