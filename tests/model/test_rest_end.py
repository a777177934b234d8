"""Free ends held at rest (zero slope) unless the data show them moving (pathfit.fit_pinned)."""

import numpy as np

from apo_cspace.pathfit import _f_quantile, fit_pinned

SIGMA = 5e-4


def _ease_out(t):
    u = 1.0 - t
    return 0.02 * (1.0 - u**2 * (2.0 - u))  # moving at the start, at rest at t = 1


def _end_errors(truth, rest, draws=300, n=12, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    errs, flags = [], []
    for _ in range(draws):
        u = truth(t) + rng.normal(0.0, SIGMA, n)
        curve = fit_pinned(t, u[:, None], 0.0, 1.0, start=[float(truth(0.0))], rest=rest)
        errs.append(curve(1.0)[0, 0] - float(truth(1.0)))
        flags.append(curve.rest[0][1])
    return np.array(errs), np.array(flags)


def test_a_resting_end_is_estimated_with_less_variance():
    free, _ = _end_errors(_ease_out, rest=False)
    held, flags = _end_errors(_ease_out, rest="auto")
    assert flags.mean() > 0.9  # the rest condition is kept on most draws
    assert np.sqrt(np.mean(held**2)) < 0.85 * np.sqrt(np.mean(free**2))
    assert abs(held.mean()) < 0.1 * SIGMA  # and it does not bias the end


def test_a_moving_end_keeps_its_slope():
    # constant speed to the end: 20 mm over the segment, far more than the noise
    def line(t):
        return 0.02 * np.asarray(t)

    errs, flags = _end_errors(line, rest="auto")
    assert flags.mean() < 0.15
    assert abs(errs.mean()) < 0.15 * SIGMA
    free, _ = _end_errors(line, rest=False)
    assert np.sqrt(np.mean(errs**2)) < 1.2 * np.sqrt(np.mean(free**2))


def test_a_slowing_end_is_not_biased_much():
    # still moving at a third of its mean speed at the end (0.3 sigma a frame, which 12
    # frames cannot tell from rest): the prior costs some bias, bounded here
    def slowing(t):
        t = np.asarray(t)
        return 0.02 * (t - 0.4 * t**2)

    errs, _ = _end_errors(slowing, rest="auto")
    free, _ = _end_errors(slowing, rest=False)
    assert abs(errs.mean()) < 0.7 * SIGMA
    assert np.sqrt(np.mean(errs**2)) < 1.35 * np.sqrt(np.mean(free**2))


def test_rest_true_gives_zero_slope_and_false_the_plain_fit():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 15)
    u = np.stack([_ease_out(t), 0.01 * t], axis=1) + rng.normal(0.0, SIGMA, (15, 2))
    held = fit_pinned(t, u, 0.0, 1.0, rest=True)
    h = 1e-6
    slope_end = (held(1.0) - held(1.0 - h)) / h
    slope_start = (held(h) - held(0.0)) / h
    np.testing.assert_allclose(slope_end, 0.0, atol=1e-4)
    np.testing.assert_allclose(slope_start, 0.0, atol=1e-4)
    assert held.rest == [(True, True), (True, True)]
    plain = fit_pinned(t, u, 0.0, 1.0, rest=False)
    assert plain.rest == [(False, False), (False, False)]
    slope_plain = (plain(1.0) - plain(1.0 - h)) / h
    assert abs(slope_plain[0, 1]) > 5e-3  # the line keeps its slope when not forced


def test_pinned_ends_are_never_constrained():
    t = np.linspace(0.0, 1.0, 10)
    u = (0.02 * t)[:, None]
    curve = fit_pinned(t, u, 0.0, 1.0, start=[0.0], end=[0.02], rest=True)
    assert curve.rest == [(False, False)]
    np.testing.assert_allclose(curve(t), u, atol=1e-9)


def test_f_quantiles():
    # F(1, nu) = t(nu)^2: tabulated 99% two-sided t quantiles; F(2, nu) in closed form
    for nu, t99 in ((5, 4.0321), (10, 3.1693), (30, 2.7500)):
        assert abs(_f_quantile(1, nu, 0.01) - t99**2) < 0.02 * t99**2
    assert abs(_f_quantile(2, 10, 0.01) - 7.5594) < 1e-3


def _end_errors_known(truth, draws=300, n=10, seed=0):
    """End errors and rest flags of short segments fitted with the noise variance known."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    errs, flags = [], []
    for _ in range(draws):
        u = truth(t) + rng.normal(0.0, SIGMA, n)
        curve = fit_pinned(t, u[:, None], 0.0, 1.0, start=[float(truth(0.0))], noise=([SIGMA**2], 1000))
        errs.append(curve(1.0)[0, 0] - float(truth(1.0)))
        flags.append(curve.rest[0][1])
    return np.array(errs), np.array(flags)


def test_a_known_noise_keeps_more_true_rests_on_short_segments():
    # 10 frames: the segment's own residual is a poor variance estimate and the F-test
    # rejects true rests; the demonstration's pooled noise does not
    _, own = _end_errors(_ease_out, rest="auto", n=10)
    errs, known = _end_errors_known(_ease_out)
    assert known.mean() > own.mean()
    assert known.mean() > 0.95
    free, _ = _end_errors(_ease_out, rest=False, n=10)
    assert np.sqrt(np.mean(errs**2)) < 0.85 * np.sqrt(np.mean(free**2))


def test_a_known_noise_still_lets_a_moving_end_move():
    errs, flags = _end_errors_known(lambda t: 0.02 * np.asarray(t))
    assert flags.mean() < 0.1
    assert abs(errs.mean()) < 0.15 * SIGMA


def test_rest_rules_per_end():
    t = np.linspace(0.0, 1.0, 15)
    u = (0.01 * (1.0 - (1.0 - t) ** 2))[:, None]  # moving at the start, at rest at the end
    curve = fit_pinned(t, u, 0.0, 1.0, rest=(False, True))
    assert curve.rest == [(False, True)]
    curve = fit_pinned(t, u, 0.0, 1.0, rest=(True, False))
    assert curve.rest == [(True, False)]
