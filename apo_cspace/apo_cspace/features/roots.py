"""Scalar root finding in theta for c-space vertices: grid brackets, bisection, double roots."""

import numpy as np

BISECT_STEPS = 20  # bracket width 0.5 deg / 2^20 ~ 1e-8 rad, then secant steps
SECANT_STEPS = 3
DERIVATIVE_STEP = 1e-6  # rad, central differences for f' at double roots


def bracketed_roots(f, grid, fg):
    """Roots of a scalar function of theta bracketed by sign changes on the grid."""
    k = np.flatnonzero(np.sign(fg[:-1]) * np.sign(fg[1:]) <= 0)
    if not len(k):
        return np.zeros(0)
    return bisect(f, grid[k].copy(), grid[k + 1].copy(), fg[k].copy(), fg[k + 1].copy())


def bisect(f, lo, hi, flo, fhi):
    """Vectorized bisection on brackets [lo, hi] with sign(f(lo)) != sign(f(hi)), then secant steps."""
    for _ in range(BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        left = np.sign(fm) * np.sign(flo) <= 0
        hi, fhi = np.where(left, mid, hi), np.where(left, fm, fhi)
        lo, flo = np.where(left, lo, mid), np.where(left, flo, fm)
    x0, f0, x1, f1 = lo, flo, hi, fhi
    for _ in range(SECANT_STEPS):  # the bracket is tiny and the function smooth: secant converges fast
        den = f1 - f0
        ok = np.abs(den) > 0
        x2 = np.where(ok, x1 - f1 * (x1 - x0) / np.where(ok, den, 1.0), x1)
        x2 = np.clip(x2, lo, hi)
        x0, f0, x1, f1 = x1, f1, x2, f(x2)
    return x1


def tangent_roots(f, grid, fg):
    """Roots the grid misses: a double root, or two roots inside one grid cell.

    At each local minimum of |f| without a sign change, f' = 0 is found by bisection; that
    point is the root when f vanishes there, and splits the cell into two sign-change
    brackets when f has the other sign there. Returns candidates: the caller checks f = 0.
    """
    a = np.abs(fg)
    same = (np.sign(fg[:-2]) == np.sign(fg[1:-1])) & (np.sign(fg[1:-1]) == np.sign(fg[2:]))  # no sign change near
    k = np.flatnonzero((a[1:-1] < a[:-2]) & (a[1:-1] <= a[2:]) & same) + 1
    if not len(k):
        return np.zeros(0)
    step = DERIVATIVE_STEP

    def df(th):
        return (f(th + step) - f(th - step)) / (2 * step)

    lo, hi = grid[k - 1].copy(), grid[k + 1].copy()
    dlo = df(lo)
    for _ in range(2 * BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        dm = df(mid)
        left = np.sign(dm) * np.sign(dlo) <= 0
        hi = np.where(left, mid, hi)
        lo, dlo = np.where(left, lo, mid), np.where(left, dlo, dm)
    tip = 0.5 * (lo + hi)
    ftip = f(tip)
    split = np.sign(ftip) * np.sign(fg[k]) < 0
    out = [tip[~split]]
    if np.any(split):
        kk, t, ft = k[split], tip[split], ftip[split]
        out.append(bisect(f, grid[kk - 1].copy(), t.copy(), fg[kk - 1].copy(), ft.copy()))
        out.append(bisect(f, t.copy(), grid[kk + 1].copy(), ft.copy(), fg[kk + 1].copy()))
    return np.concatenate(out)
