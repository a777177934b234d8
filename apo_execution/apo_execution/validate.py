"""Validation of a path before any motion: limits, continuity, penetration, agreement with its
model (consistency.py), timing.

``validate(scene, path, config)`` returns ``(trajectory, None)`` when the robot may move,
or ``(None, Refusal)`` naming the field and the reason. The robot never moves otherwise.
"""

from dataclasses import dataclass

import numpy as np

from apo_contacts.features import FeatureTable
from apo_cspace.pathclear import interval_samples
from apo_execution.consistency import check_consistency
from apo_execution.geometry import penetration_depth
from apo_execution.trajectory import parametrize

LIMIT_SLACK = 1e-6  # relative slack on velocity/acceleration checks (float rounding)


@dataclass(frozen=True)
class Refusal:
    """Why a path was refused: ``where`` (field, e.g. "path[12]") and ``reason`` (one line)."""

    where: str
    reason: str

    def __str__(self):
        return f"{self.where}: {self.reason}"


def validate(scene, path, config, table=None):
    """Check an ExecPath; returns (Trajectory, None) or (None, Refusal)."""
    table = table or FeatureTable(scene)
    q = path.q
    lim = config.limits.arrays()
    tol = config.tol
    if not np.all(np.isfinite(q)):
        i = int(np.flatnonzero(~np.all(np.isfinite(q), axis=1))[0])
        return None, Refusal(f"path[{i}]", "not a finite configuration")
    if path.partial and not config.allow_partial:
        c = path.coverage
        return None, Refusal("coverage", f"the model covers {c['observations']} of {c['expected']} observations "
                                         "of its demonstration (a partial model; allow it explicitly to run it)")
    names = ("x", "y", "theta")
    for j in range(3):
        out = np.flatnonzero((q[:, j] < lim["lower"][j]) | (q[:, j] > lim["upper"][j]))
        if len(out):
            i = int(out[0])
            return None, Refusal(f"path[{i}]", f"{names[j]} = {q[i, j]:.4f} outside the joint limits "
                                             f"[{lim['lower'][j]:.4f}, {lim['upper'][j]:.4f}]")
    step = np.abs(np.diff(q, axis=0))
    jump = np.flatnonzero((np.hypot(step[:, 0], step[:, 1]) > tol.max_step_m) | (step[:, 2] > tol.max_step_rad))
    if len(jump):
        i = int(jump[0]) + 1
        return None, Refusal(f"path[{i}]", f"discontinuous: jumps {1e3 * np.hypot(*step[i - 1, :2]):.2f} mm, "
                                         f"{np.degrees(step[i - 1, 2]):.2f} deg from the previous sample")
    rho = table.m_radius
    for k in range(len(path.segments) - 1):
        a, b = path.segments[k].end, path.segments[k + 1].start
        gap = float(np.sqrt(np.sum((a[:2] - b[:2]) ** 2) + (rho * (a[2] - b[2])) ** 2))
        if gap > tol.segment_gap_m:
            return None, Refusal(f"segments[{k + 1}].start", f"does not meet segments[{k}].end "
                                                           f"(gap {1e3 * gap:.3f} mm)")
    checks, owner = densify(q, tol.check_step_m, rho)
    depth = penetration_depth(table, checks)
    worst = int(np.argmax(depth))
    if depth[worst] > tol.max_penetration_m:
        i = int(owner[worst])
        where = f"path[{i}]" if np.allclose(checks[worst], q[i]) else f"path[{i}..{i + 1}]"
        return None, Refusal(where, f"penetrates a fixed part by {1e3 * depth[worst]:.3f} mm "
                                    f"(tolerance {1e3 * tol.max_penetration_m:.3f} mm)")
    mismatch = check_consistency(path, table)  # the path against its own model
    if mismatch:
        return None, Refusal(*mismatch)
    traj = parametrize(q, lim["max_velocity"], lim["max_acceleration"], config.speed_scale)
    if not traj.duration <= config.max_duration_s:
        return None, Refusal("path", f"the trajectory would take {traj.duration:.4g} s, more than the "
                                     f"{config.max_duration_s:g} s limit (speed scale {config.speed_scale:g})")
    vmax = lim["max_velocity"] * (1 + LIMIT_SLACK)
    amax = lim["max_acceleration"] * (1 + LIMIT_SLACK)
    vel = traj.peak_velocity()
    if np.any(vel > vmax):
        i = int(np.argmax(np.max(vel / vmax, axis=1)))
        return None, Refusal(f"path[{int(traj.index[i])}]", "velocity limit exceeded after time parametrisation")
    acc = traj.peak_acceleration()
    if np.any(acc > amax):
        i = int(np.argmax(np.max(acc / amax, axis=1)))
        return None, Refusal(f"path[{int(traj.index[i])}]",
                             "acceleration limit exceeded after time parametrisation (path too jagged)")
    return traj, None


def densify(q, step, rho):
    """Configurations along the piecewise-linear path q (n, 3) at most ``step`` apart (rho-weighted
    metric), and the index of the interval (its first sample) each comes from."""
    pts, owner = interval_samples(q[:-1], np.diff(q, axis=0), step, rho, both_ends=False)
    return np.vstack([pts, q[-1:]]), np.concatenate([owner, [len(q) - 1]])
