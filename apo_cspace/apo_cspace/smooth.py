"""Local quadratic smoothing of an observation log (Savitzky-Golay on the actual time stamps).

Selection compares observations with nearby c-space features; one frame's noise (0.5 mm)
is as large as a tight hole's clearance. Averaging each observation with its neighbours
by a local quadratic in time lowers that noise by sqrt(VARIANCE_FACTOR) without the lag
of a moving average, and bends only within ``half`` frames of a kink in the motion.
"""

import numpy as np

VARIANCE_FACTOR = {2: 0.486, 3: 0.333}  # centre-point variance of a quadratic fit over 2h+1 points


def local_quadratic(t, poses, half=3):
    """Smoothed poses (N, 3): each the value at t_i of a quadratic fitted to frames i-half..i+half."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(poses, dtype=float)
    n = len(t)
    if n < 3:
        return q.copy()
    offs = np.arange(-half, half + 1)
    idx = np.arange(n)[:, None] + offs[None, :]
    w = ((idx >= 0) & (idx < n)).astype(float)
    idx = np.clip(idx, 0, n - 1)
    span = max(float(np.median(np.diff(t))), 1e-12) * half
    dt = (t[idx] - t[:, None]) / span
    design = np.stack([np.ones_like(dt), dt, dt**2], axis=2) * w[..., None]  # (n, m, 3)
    ata = np.einsum("nmi,nmj->nij", design, design) + 1e-12 * np.eye(3)
    atb = np.einsum("nmi,nmk->nik", design, q[idx] * w[..., None])
    coef = np.linalg.solve(ata, atb)  # (n, 3, 3): polynomial coefficients per coordinate
    return coef[:, 0, :]
