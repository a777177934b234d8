"""Does a model's path agree with the model it came with? Checked before any motion.

A model JSON carries its path and, separately, its segments (contact sets, time spans) and
the corrected observations. An edited or damaged file can change one without the other;
the executor then runs a path whose contacts and timing are not the model's. Three checks,
each a Refusal naming the first sample that fails:

- **on its features**: every path sample inside a contact segment's time span satisfies
  that segment's contact constraints (the c-space feature's residual) within
  FEATURE_TOL_M;
- **through its observations**: the path, at each observation's time, is within
  CORRECTED_TOL_M (rho-weighted in theta) of the observation's corrected configuration;
- **its timing**: the path spans the observations' first to last time (within half a
  frame), and every observation interval holds path samples: no zero, compressed or
  stretched time. (The executor re-times the path by its velocity limits; the model's
  times say which segment, hence which contacts, each sample belongs to.)

A path of bare poses (no segments) has nothing to agree with and passes.
"""

import numpy as np

from apo_cspace.constraints import stack_constraints

FEATURE_TOL_M = 1e-3  # on-feature samples: ~1e-17 m; corner-pushed ones measured up to 0.18 mm (corner-pivot)
CORRECTED_TOL_M = 1e-3  # path vs corrected observations at their times (the path is fitted through them)
TIME_TOL_FRAMES = 0.5  # path ends vs first/last observation, in median frame intervals


def check_consistency(path, table):
    """None when ``path`` (ExecPath) agrees with its model, else (where, reason)."""
    if not path.segments:
        return None
    if path.obs_t is None or len(path.obs_t) < 2:
        return "observations", "the model has segments but fewer than 2 observations: its path cannot be checked"
    return _timing(path) or _on_features(path, table) or _through_observations(path, table)


def _timing(path):
    t, obs = path.samples[:, 0], path.obs_t
    frame = float(np.median(np.diff(obs)))
    if not frame > 0:
        return "observations", "observation times do not advance"
    tol = TIME_TOL_FRAMES * frame
    span, obs_span = t[-1] - t[0], obs[-1] - obs[0]
    if abs(t[0] - obs[0]) > tol or abs(t[-1] - obs[-1]) > tol:
        return "path", (f"path spans t = {t[0]:.6g} .. {t[-1]:.6g} s ({span:.4g} s), the observations "
                        f"{obs[0]:.6g} .. {obs[-1]:.6g} s ({obs_span:.4g} s): its timing is not the model's")
    # every observation interval [obs[i], obs[i+1]] must hold a path sample (formats.md)
    lo = np.searchsorted(t, obs[:-1] - 1e-9, side="left")
    hi = np.searchsorted(t, obs[1:] + 1e-9, side="right")
    empty = np.flatnonzero(hi <= lo)
    if len(empty):
        i = int(empty[0])
        return "path", (f"no path sample between observations {i} and {i + 1} "
                        f"(t = {obs[i]:.6g} .. {obs[i + 1]:.6g} s): the path's time is compressed or stretched")
    return None


def _on_features(path, table):
    t, q = path.samples[:, 0], path.q
    for k, seg in enumerate(path.segments):
        if not seg.contacts:
            continue
        a, b = seg.span if seg.span is not None else (seg.t0, seg.t1)
        idx = np.flatnonzero((t >= a) & (t <= b))
        if not len(idx):
            continue
        g = np.abs(stack_constraints(table, seg.contacts, q[idx])[0])
        worst = np.max(g, axis=1) if g.size else np.zeros(len(idx))
        j = int(np.argmax(worst))
        if worst[j] > FEATURE_TOL_M:
            return f"path[{int(idx[j])}]", (f"lies {1e3 * worst[j]:.3f} mm off segments[{k}]'s contacts "
                                            f"(tolerance {1e3 * FEATURE_TOL_M:.3f} mm): the path is not the model's")
    return None


def _through_observations(path, table):
    t, q = path.samples[:, 0], path.q
    have = np.all(np.isfinite(path.corrected), axis=1)
    if not have.any():
        return None
    at = np.column_stack([np.interp(path.obs_t[have], t, q[:, j]) for j in range(3)])
    d = at - path.corrected[have]
    dist = np.hypot(np.hypot(d[:, 0], d[:, 1]), table.m_radius * d[:, 2])
    j = int(np.argmax(dist))
    if dist[j] > CORRECTED_TOL_M:
        i = int(np.flatnonzero(have)[j])
        return f"observations[{i}]", (f"the path passes {1e3 * dist[j]:.3f} mm from this observation's corrected "
                                      f"configuration (tolerance {1e3 * CORRECTED_TOL_M:.3f} mm): "
                                      "the path is not the model's")
    return None
