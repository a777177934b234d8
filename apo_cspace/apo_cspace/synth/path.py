"""Exact leg paths: free polylines and quasi-static compliant motion along contacts.

A leg's path is ``pose(lam)`` for ``lam`` in [0, lam_end] (lam = 1 is the commanded
target / last waypoint). In contact the part is at the weighted-nearest point of the
declared contacts' manifold to the commanded pose (``project_numeric``). Stops are found
on a grid and refined by bisection on a scalar that changes sign at the event.
"""

import functools
from dataclasses import dataclass

import numpy as np

from apo_contacts.contacts import Contact
from apo_contacts.errors import InputError
from apo_cspace.constraints import residual_and_jacobian, stack_constraints
from apo_cspace.numeric import project_numeric

GRID = 400  # samples per leg when looking for the first stop event
BISECT_ITERS = 70  # bisection steps on lam (2**-70 of a leg: far below 1e-12 m)
SIMULTANEOUS = 1e-9  # events this close in lam (fraction of a leg) happen together
HOLD_TOL = 1e-9  # declared contacts must hold to this (m)


@dataclass
class LegPath:
    """A solved leg: ``pose(lam)`` is exact for lam in [0, lam_end]; ``end`` = pose(lam_end)."""

    leg: object
    table: object
    start: np.ndarray
    command_end: np.ndarray  # commanded pose at lam = 1 (target / last waypoint)
    lam_end: float = 1.0
    end: np.ndarray = None
    knots: np.ndarray = None  # (k+1, 3) commanded polyline incl. the start
    cum: np.ndarray = None  # normalised cumulative weighted length at each knot

    def command(self, lam):
        """Commanded poses (N, 3): straight between the knots, by normalised weighted length."""
        lam = np.atleast_1d(np.asarray(lam, dtype=float))
        return np.stack([np.interp(lam, self.cum, self.knots[:, k]) for k in range(3)], axis=1)

    def pose(self, lam):
        lam = np.atleast_1d(np.asarray(lam, dtype=float))
        q = self.command(lam)
        if not self.leg.free:
            q = project_numeric(self.table, self.leg.contacts, q, keep_theta=self.leg.keep_theta).poses
        if self.end is not None:
            q[lam >= self.lam_end] = self.end
        return q


def made_function(table, contact, poses):
    """Scalar (N,) that is > 0 before ``contact`` is made and crosses 0 when it is (m)."""
    if contact.kind in ("ve", "ev"):
        return residual_and_jacobian(table, contact, poses)[0][:, 0]
    if contact.kind == "ee":  # sum of the end vertices' distances; flushness is checked after
        ends = table.moving_edge_vertices(contact.moving)
        d = [residual_and_jacobian(table, Contact("ve", v, contact.fixed), poses)[0][:, 0] for v in ends]
        return d[0] + d[1]
    raise ValueError(f"no made-function for {contact.kind}")


def extent_margin(table, contact, poses):
    """(N,) distance (m) inside the contact's extent: >= 0 while the contact can hold."""
    q = np.atleast_2d(poses)
    kind, i = contact.kind, table.index(contact.moving)[1]
    j = table.index(contact.fixed)[1]
    if kind == "vv":
        return np.full(len(q), np.inf)
    if kind == "ev":
        a = table.mv[table.m_start[i]]
        d = table.m_dir[i]
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        aw = np.stack([c * a[0] - s * a[1], s * a[0] + c * a[1]], axis=1) + q[:, :2]
        dw = np.stack([c * d[0] - s * d[1], s * d[0] + c * d[1]], axis=1)
        p = np.sum((table.fv[j][None, :] - aw) * dw, axis=1)
        return np.minimum(p, table.m_len[i] - p)
    vi = i if kind == "ve" else table.m_start[i]
    v = table.world_moving_vertices(q)[:, vi, :]
    p = (v - table.fv[table.f_start[j]][None, :]) @ table.f_dir[j]
    length = table.f_len[j] + (table.m_len[i] if kind == "ee" else 0.0)
    return np.minimum(p, length - p)


def _first_crossing(values):
    """Index k of the first grid sample with value <= 0 after a positive start, or None."""
    bad = np.flatnonzero(values <= 0.0)
    return int(bad[0]) if len(bad) else None


def _event(q, kind, contact, fn):
    """(first grid index where fn <= 0 past the start, kind, contact, fn)."""
    return (_first_crossing(fn(q)[1:]), kind, contact, fn)


def _coordinate_gap(stop, sign, q):
    return sign * (stop.value - q[:, stop.coord])


def _bisect(f, lo, hi):
    """Root of a scalar f on [lo, hi] with f(lo) > 0 >= f(hi)."""
    for _ in range(BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        if f(mid) > 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return hi


def solve_leg(table, leg, start, source):
    """Solve one leg from ``start``; raises InputError when the leg cannot be executed."""
    where = f"legs[{leg.index}] ({leg.name})"
    start = np.asarray(start, dtype=float)
    if leg.contacts:
        g, _ = stack_constraints(table, leg.contacts, start[None, :])
        if np.max(np.abs(g)) > HOLD_TOL:
            raise InputError(
                source, where, f"declared contacts do not hold at the leg's start (residual {np.max(np.abs(g)):.3g} m)"
            )
    if leg.free:
        knots = np.vstack([start, leg.waypoints])
    else:
        target = start.copy()
        for k, v in leg.target.items():
            target[k] = v
        knots = np.vstack([start, leg.via, target]) if leg.via is not None else np.vstack([start, target])
    seg = np.diff(knots, axis=0)
    lens = np.sqrt(seg[:, 0] ** 2 + seg[:, 1] ** 2 + (table.m_radius * seg[:, 2]) ** 2)
    if lens.sum() <= 0:
        raise InputError(source, where, "the commanded pose does not move")
    cum = np.concatenate([[0.0], np.cumsum(lens) / lens.sum()])
    path = LegPath(leg, table, start, knots[-1], knots=knots, cum=cum)
    lam = np.linspace(0.0, 1.0, GRID + 1)
    q = path.pose(lam)
    if not leg.free:
        res = stack_constraints(table, leg.contacts, q)[0]
        res = np.max(np.abs(res), axis=1)
        if np.max(res) > HOLD_TOL:
            k = int(np.argmax(res))
            raise InputError(
                source,
                where,
                f"the contacts cannot be kept toward the target (residual {res[k]:.3g} m at {lam[k]:.2f} of the leg)",
            )
    events = []  # (grid index, name, scalar function of poses)
    stop = leg.stop
    for c in sorted(leg.contacts):
        if c.kind == "vv":
            continue
        events.append(_event(q, "breaks", c, functools.partial(extent_margin, table, c)))
    if stop.kind == "made":
        fn = functools.partial(made_function, table, stop.contact)
        h0 = fn(q[:1])[0]
        if h0 <= HOLD_TOL:
            raise InputError(
                source, f"{where}.until", f"{stop.contact} is already made (or penetrating) at the leg's start"
            )
        events.append(_event(q, "made", stop.contact, fn))
    elif stop.kind == "coordinate":
        sign = np.sign(stop.value - q[0, stop.coord]) or 1.0
        events.append(_event(q, "coordinate", None, functools.partial(_coordinate_gap, stop, sign)))
    hits = [e for e in events if e[0] is not None]
    if not hits:
        if stop.kind != "target":
            raise InputError(
                source, f"{where}.until", "the stop condition is never met (the leg reaches its target first)"
            )
        path.lam_end, path.end = 1.0, q[-1].copy()
        return path
    k_min = min(e[0] for e in hits)
    roots = []  # events in the first bracket(s): exact instants, earliest first
    for k, kind, contact, fn in hits:
        if k <= k_min + 1:
            root = _bisect(lambda x, fn=fn: fn(path.pose(x))[0], lam[k], lam[k + 1])
            wanted = kind == stop.kind and (kind == "coordinate" or contact == stop.contact)
            roots.append((root, not wanted, kind, contact))
    roots.sort()
    lam_end, _, kind, contact = roots[0]
    wanted = [r for r in roots if not r[1] and r[0] <= lam_end + SIMULTANEOUS]
    if not wanted:
        what = f"{contact} reaches the end of its extent" if kind == "breaks" else kind
        raise InputError(source, where, f"{what} at {lam_end:.3f} of the leg, before its stop condition")
    lam_end, _, kind, contact = wanted[0]
    end = path.pose(lam_end)[0]
    if kind == "made":
        off = np.max(np.abs(residual_and_jacobian(table, contact, end[None, :])[0]))
        if off > HOLD_TOL:
            raise InputError(
                source,
                f"{where}.until",
                f"{contact} is not made cleanly (residual {off:.3g} m when its edge reaches the line)",
            )
        margin = extent_margin(table, contact, end[None, :])[0]
        if margin < -HOLD_TOL:
            raise InputError(
                source,
                f"{where}.until",
                f"{contact} is met outside its extent ({-margin:.3g} m beyond the edge): not a real contact",
            )
        polished = project_numeric(table, leg.contacts | {contact}, end[None, :])
        if polished.converged[0]:
            end = polished.poses[0]
    elif leg.contacts:
        end = project_numeric(table, leg.contacts, end[None, :]).poses[0]
    path.lam_end, path.end = float(lam_end), end
    return path


def solve_motion(table, motion):
    """Solve every leg in order; returns the list of LegPath (end of k = start of k+1)."""
    paths, pose = [], motion.start
    for leg in motion.legs:
        p = solve_leg(table, leg, pose, motion.source)
        paths.append(p)
        pose = p.end
    return paths
