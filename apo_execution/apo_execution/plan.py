"""Sampling-based insertion planning with OMPL (RRTConnect) in (x, y, theta), for comparison.

Same collision model as validation and modeling: apo_contacts.collision.collides (touching is
allowed, penetration beyond 1e-6 m is not). States are (x, y, rho * theta) so one metric
serves all three; a motion is valid when every configuration along it at ``resolution_m``
spacing is collision-free (checked in one vectorized call).
"""

import math
import time

import numpy as np

from apo_contacts.collision import collides
from apo_contacts.features import FeatureTable

BOUNDS_MARGIN_M = 0.03  # free space around the fixed parts and the start/goal the planner may use
THETA_MARGIN_RAD = math.pi / 2


def plan_insertion(scene, start, goal, time_limit_s=30.0, resolution_m=5e-5, planner="RRTConnect", range_m=None):
    """Plan from start to goal (x, y, theta); dict(solved, time_s, path (n, 3) or None, checks).

    ``range_m``: the planner's longest tree edge (None: OMPL's default, 20 % of the space extent).
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    table = FeatureTable(scene)
    rho = table.m_radius
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    pts = np.vstack([b.polygon for b in scene.fixed] + [start[None, :2], goal[None, :2]])
    lo = np.r_[pts.min(axis=0) - BOUNDS_MARGIN_M, rho * (min(start[2], goal[2]) - THETA_MARGIN_RAD)]
    hi = np.r_[pts.max(axis=0) + BOUNDS_MARGIN_M, rho * (max(start[2], goal[2]) + THETA_MARGIN_RAD)]
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    counter = {"states": 0}

    def to_q(s):
        return np.array([s[0], s[1], s[2] / rho])

    def valid(s):
        counter["states"] += 1
        return not bool(collides(table, to_q(s)[None])[0])

    class Motion(ob.MotionValidator):
        def checkMotion(self, a, b, *last):
            qa, qb = to_q(a), to_q(b)
            d = qb - qa
            n = max(2, int(math.ceil(math.sqrt(d[0] ** 2 + d[1] ** 2 + (rho * d[2]) ** 2) / resolution_m)) + 1)
            q = qa + np.linspace(0.0, 1.0, n)[:, None] * d
            counter["states"] += n
            return not bool(np.any(collides(table, q)))

    ss.setStateValidityChecker(valid)
    motion = Motion(si)
    si.setMotionValidator(motion)
    s0, s1 = space.allocState(), space.allocState()
    for s, q in ((s0, start), (s1, goal)):
        s[0], s[1], s[2] = float(q[0]), float(q[1]), float(rho * q[2])
    ss.setStartAndGoalStates(s0, s1)
    algo = getattr(og, planner)(si)
    if range_m:
        algo.setRange(float(range_m))
    ss.setPlanner(algo)
    clock = time.perf_counter()
    status = ss.solve(float(time_limit_s))
    elapsed = time.perf_counter() - clock
    solved = bool(status) and ss.haveExactSolutionPath()
    path = None
    if solved:
        p = ss.getSolutionPath()
        path = np.array([to_q(p.getState(i)) for i in range(p.getStateCount())])
    return {"solved": solved, "time_s": elapsed, "path": path, "checks": counter["states"], "planner": planner}
