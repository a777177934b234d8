"""Time parametrisation of a configuration path under joint velocity/acceleration limits.

The commanded motion passes through every path sample; between samples each joint follows
a monotone cubic Hermite curve (Fritsch-Carlson slopes: zero where the joint reverses or
stops), so velocity is continuous and no joint ever overshoots its sample values (a path
flush against a wall is never commanded into it). Interval durations start at the shortest
the velocity limits allow and are stretched where the cubic's velocity or acceleration
exceeds a limit, until none does.
"""

import bisect
from dataclasses import dataclass

import numpy as np

MIN_INTERVAL_S = 1e-4  # shortest interval duration (s)
MAX_PASSES = 500
SLACK = 1.0 + 1e-9  # stretching stops when every limit holds within this factor
DUPLICATE_EPS = 1e-12  # samples closer than this (m / rad) are merged
HERMITE_PEAK = 1.5  # peak speed of a cubic with zero end slopes, in units of its mean speed


@dataclass(frozen=True)
class Trajectory:
    """Timed waypoints t (n,) s, q (n, 3), node velocities m (n, 3) of the Hermite cubics.

    ``index`` (n,) maps each waypoint back to its row in the input path.
    """

    t: np.ndarray
    q: np.ndarray
    m: np.ndarray
    index: np.ndarray

    @property
    def duration(self):
        return float(self.t[-1])

    def __post_init__(self):
        # per-interval power-basis coefficients of the Hermite cubics, in s = (t - t_k) / h
        h = np.diff(self.t)[:, None]
        q0, q1 = self.q[:-1], self.q[1:]
        m0, m1 = self.m[:-1] * h, self.m[1:] * h
        coef = np.stack([q0, m0, 3 * (q1 - q0) - 2 * m0 - m1, 2 * (q0 - q1) + m0 + m1], axis=1)
        object.__setattr__(self, "_coef", coef)  # (n-1, 4, 3)
        object.__setattr__(self, "_h", h[:, 0])
        object.__setattr__(self, "_tlist", self.t.tolist())

    def sample(self, time):
        """Commanded (q (3,), qd (3,), k) at a time (clamped to the ends).

        k is the waypoint the current interval starts from (the last waypoint once at the end).
        """
        n = len(self._tlist)
        if time <= 0 or n == 1:
            return self.q[0].copy(), np.zeros(3), 0
        if time >= self._tlist[-1]:
            return self.q[-1].copy(), np.zeros(3), n - 1
        k = min(max(bisect.bisect_right(self._tlist, time) - 1, 0), n - 2)
        h = self._h[k]
        s = (time - self._tlist[k]) / h
        c0, c1, c2, c3 = self._coef[k]
        q = c0 + s * (c1 + s * (c2 + s * c3))
        qd = (c1 + s * (2 * c2 + 3 * s * c3)) / h
        return q, qd, k

    def peak_velocity(self):
        """Largest |joint velocity| (n-1, 3) within each interval."""
        return _interval_peaks(np.diff(self.t), self.q, self.m)[0]

    def peak_acceleration(self):
        """Largest |joint acceleration| (n-1, 3) within each interval."""
        return _interval_peaks(np.diff(self.t), self.q, self.m)[1]


def pchip_slopes(dt, q):
    """Fritsch-Carlson node velocities (n, 3) for intervals dt (n-1,); zero at both ends."""
    sec = np.diff(q, axis=0) / dt[:, None]
    m = np.zeros_like(q)
    a, b = sec[:-1], sec[1:]
    w1 = (2 * dt[1:] + dt[:-1])[:, None]
    w2 = (dt[1:] + 2 * dt[:-1])[:, None]
    same = (a * b) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / a + w2 / b)
    m[1:-1] = np.where(same, hm, 0.0)
    return m


def _interval_peaks(dt, q, m):
    """Peak |velocity| and |acceleration| (each (n-1, 3)) of the Hermite cubics."""
    h = dt[:, None]
    d = np.diff(q, axis=0)
    m0, m1 = m[:-1] * h, m[1:] * h  # slopes in units of the interval
    # position p(s) = h00 q0 + h10 m0 + h01 q1 + h11 m1; p'(s)/h is velocity, p''(s)/h^2 acceleration
    c2 = 3 * (m0 + m1) - 6 * d  # p'(s) = c0 + c1 s + c2 s^2
    c1 = 6 * d - 4 * m0 - 2 * m1
    c0 = m0
    with np.errstate(divide="ignore", invalid="ignore"):
        s_star = np.where(np.abs(c2) > 1e-300, -c1 / (2 * c2), 0.0)
    s_star = np.clip(np.nan_to_num(s_star), 0.0, 1.0)
    vals = [np.abs(c0), np.abs(c0 + c1 + c2), np.abs(c0 + c1 * s_star + c2 * s_star**2)]
    vpk = np.max(vals, axis=0) / h
    apk = np.maximum(np.abs(c1), np.abs(c1 + 2 * c2)) / h**2  # p'' is linear in s
    return vpk, apk


def parametrize(path, max_velocity, max_acceleration, speed_scale=1.0):
    """Time-parametrise path (n, 3) within limits; returns a Trajectory starting at t = 0."""
    q = np.asarray(path, dtype=float)
    keep = np.concatenate([[True], np.any(np.abs(np.diff(q, axis=0)) > DUPLICATE_EPS, axis=1)])
    index = np.flatnonzero(keep)
    q = q[keep]
    if len(q) == 1:
        return Trajectory(np.zeros(1), q, np.zeros((1, 3)), index)
    vmax = np.asarray(max_velocity, dtype=float) * speed_scale
    amax = np.asarray(max_acceleration, dtype=float)
    dq = np.abs(np.diff(q, axis=0))
    dt = np.maximum(np.max(HERMITE_PEAK * dq / vmax, axis=1), MIN_INTERVAL_S)
    for _ in range(MAX_PASSES):
        m = pchip_slopes(dt, q)
        vpk, apk = _interval_peaks(dt, q, m)
        fv = np.max(vpk / vmax, axis=1)  # stretching an interval by f divides v by ~f, a by ~f^2
        fa = np.sqrt(np.max(apk / amax, axis=1))
        f = np.maximum(fv, fa)
        if f.max() <= SLACK:
            break
        grow = np.maximum(f, 1.0)
        # neighbours share node slopes: stretch them a little too so the iteration settles
        grow[1:] = np.maximum(grow[1:], np.sqrt(grow[:-1]))
        grow[:-1] = np.maximum(grow[:-1], np.sqrt(grow[1:]))
        dt = dt * np.where(f > SLACK, grow * SLACK, np.where(grow > 1, grow, 1.0))
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return Trajectory(t, q, pchip_slopes(dt, q), index)
