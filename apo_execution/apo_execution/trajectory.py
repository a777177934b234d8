"""Time parametrisation of a configuration path under joint velocity/acceleration limits.

The path is kept as given (piecewise linear between its samples); only the times are
chosen. Each interval first gets the shortest duration its joint velocities allow; then
intervals are stretched around every sample whose velocity change (finite-difference
acceleration, rest at both ends) exceeds a limit, until none does.
"""

from dataclasses import dataclass

import numpy as np

MIN_INTERVAL_S = 1e-4  # shortest interval duration (s)
MAX_PASSES = 500
ACCEL_SLACK = 1.0 + 1e-9  # stretching stops when every node is within limits * slack
DUPLICATE_EPS = 1e-12  # samples closer than this (m / rad) are merged


@dataclass(frozen=True)
class Trajectory:
    """Timed waypoints: t (n,) s, q (n, 3) and the constant velocity v (n-1, 3) of each interval.

    ``index`` (n,) maps each waypoint back to its row in the input path.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    index: np.ndarray

    @property
    def duration(self):
        return float(self.t[-1])

    def sample(self, time):
        """Commanded (q (3,), qd (3,), k) at a time (clamped to the ends).

        k is the waypoint the current interval starts from (the last waypoint once at the end).
        """
        if time <= 0 or len(self.t) == 1:
            return self.q[0].copy(), np.zeros(3), 0
        if time >= self.t[-1]:
            return self.q[-1].copy(), np.zeros(3), len(self.t) - 1
        k = int(np.searchsorted(self.t, time, side="right")) - 1
        k = min(max(k, 0), len(self.v) - 1)
        return self.q[k] + self.v[k] * (time - self.t[k]), self.v[k].copy(), k

    def accelerations(self):
        """Finite-difference accelerations (n, 3) at the waypoints, rest before and after."""
        return node_accelerations(np.diff(self.t), self.v)


def node_accelerations(dt, v):
    """Acceleration (n, 3) at each node of intervals dt (n-1,) with velocities v (n-1, 3)."""
    zero = np.zeros((1, 3))
    vv = np.vstack([zero, v, zero])
    dd = np.concatenate([[0.0], dt, [0.0]])
    span = 0.5 * (dd[:-1] + dd[1:])
    return (vv[1:] - vv[:-1]) / span[:, None]


def parametrize(path, max_velocity, max_acceleration, speed_scale=1.0):
    """Time-parametrise path (n, 3) within limits; returns a Trajectory starting at t = 0."""
    q = np.asarray(path, dtype=float)
    keep = np.concatenate([[True], np.any(np.abs(np.diff(q, axis=0)) > DUPLICATE_EPS, axis=1)])
    index = np.flatnonzero(keep)
    q = q[keep]
    if len(q) == 1:
        return Trajectory(np.zeros(1), q, np.zeros((0, 3)), index)
    vmax = np.asarray(max_velocity, dtype=float) * speed_scale
    amax = np.asarray(max_acceleration, dtype=float)
    dq = np.diff(q, axis=0)
    dt = np.maximum(np.max(np.abs(dq) / vmax, axis=1), MIN_INTERVAL_S)
    for _ in range(MAX_PASSES):
        ratio = np.max(np.abs(node_accelerations(dt, dq / dt[:, None])) / amax, axis=1)  # (n,)
        if ratio.max() <= ACCEL_SLACK:
            break
        # stretching both intervals next to a node by f divides its acceleration by f^2
        f = np.sqrt(np.maximum(ratio, 1.0))
        dt = dt * np.maximum(f[:-1], f[1:])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return Trajectory(t, q, dq / dt[:, None], index)
