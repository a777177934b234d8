"""The vectorized detector equals a plain per-pose, per-pair loop; exact contacts match shapely."""

import math

import numpy as np
import pytest
import shapely
from contacts_support import L_PEG, PEG_IN_HOLE, U_SLOT, make_table
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from apo_contacts.contacts import Contact
from apo_contacts.detect import default_angle_slack, detect_pairs, true_contacts
from apo_contacts.scene import Tolerances

TOL = Tolerances(**PEG_IN_HOLE["tolerances"])
BORDER = 1e-9  # a reference test value this close to its threshold is ambiguous in floating point

TABLES = {"hole": make_table(PEG_IN_HOLE), "uslot": make_table(U_SLOT), "lpeg": make_table(L_PEG)}


def rot(theta, v):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def reference(t, pose, tol):
    """(sure, ambiguous) contact sets of one pose, by a loop over every feature pair."""
    x, y, th = pose
    T = np.array([x, y])
    slack = tol.ve
    thr = math.cos(math.pi / 2 + default_angle_slack(tol))
    n = len(t.mv)
    world = [T + rot(th, v) for v in t.mv]
    sure, amb = set(), set()

    def decide(contact, margins):
        if min(margins) > BORDER:
            sure.add(contact)
        elif min(margins) > -BORDER:
            amb.add(contact)

    def leaving_moving(i):  # world unit vectors of the body edges leaving moving vertex i
        return [rot(th, t.m_dir[i]), rot(th, -t.m_dir[(i - 1) % n])]

    def leaving_fixed(j):
        out = [e for e in range(len(t.f_start)) if t.f_start[e] == j][0]
        inc = [e for e in range(len(t.f_end)) if t.f_end[e] == j][0]
        return [t.f_dir[out], -t.f_dir[inc]], inc, out

    for i in range(n):
        for j in range(len(t.f_start)):
            if t.fe_seam[j] or not t.m_convex[i]:
                continue
            rel = world[i] - t.fv[t.f_start[j]]
            d, p = rel @ t.f_normal[j], rel @ t.f_dir[j]
            app = [t.f_normal[j] @ u - thr for u in leaving_moving(i)]
            decide(Contact("ve", t.mv_names[i], t.fe_names[j]), [tol.ve - abs(d), p + slack, t.f_len[j] + slack - p, *app])
    for e in range(n):
        a0 = world[t.m_start[e]]
        de, ne = rot(th, t.m_dir[e]), rot(th, t.m_normal[e])
        for j in range(len(t.fv)):
            if t.fv_seam[j] or not t.fv_convex[j]:
                continue
            rel = t.fv[j] - a0
            d, p = rel @ ne, rel @ de
            app = [ne @ w - thr for w in leaving_fixed(j)[0]]
            decide(Contact("ev", t.me_names[e], t.fv_names[j]), [tol.ve - abs(d), p + slack, t.m_len[e] + slack - p, *app])
    for i in range(n):
        for j in range(len(t.fv)):
            if t.fv_seam[j]:
                continue
            dist = float(np.hypot(*(world[i] - t.fv[j])))
            ws, inc, out = leaving_fixed(j)
            ve_m = [min(t.f_normal[f] @ u - thr for u in leaving_moving(i)) for f in (inc, out)]
            ev_m = [min(rot(th, t.m_normal[e]) @ w - thr for w in ws) for e in ((i - 1) % n, i)]
            if t.m_convex[i] and t.fv_convex[j]:
                cone = max(*ve_m, *ev_m)
            elif t.m_convex[i]:
                cone = min(ve_m)
            elif t.fv_convex[j]:
                cone = min(ev_m)
            else:
                cone = -1.0
            decide(Contact("vv", t.mv_names[i], t.fv_names[j]), [tol.vv - dist, cone])
    for e in range(n):
        a0, a1 = world[t.m_start[e]], world[t.m_end[e]]
        ne = rot(th, t.m_normal[e])
        for j in range(len(t.f_start)):
            if t.fe_seam[j]:
                continue
            p0 = t.fv[t.f_start[j]]
            s0, s1 = (a0 - p0) @ t.f_dir[j], (a1 - p0) @ t.f_dir[j]
            d0, d1 = (a0 - p0) @ t.f_normal[j], (a1 - p0) @ t.f_normal[j]
            lo, hi = max(0.0, min(s0, s1)), min(t.f_len[j], max(s0, s1))
            mid = 0.5 * (lo + hi)
            off = d0 + (d1 - d0) * (mid - s0) / (s1 - s0) if s1 != s0 else math.inf
            margins = [tol.ee_angle - (1 + ne @ t.f_normal[j]), hi - lo - 1e-9, tol.ee_offset - abs(off)]
            decide(Contact("ee", t.me_names[e], t.fe_names[j]), margins)
    return sure, amb


near_contact = st.tuples(
    st.floats(-0.003, 0.003), st.floats(-0.052, 0.004), st.floats(-0.4, 0.4)
) | st.tuples(st.floats(-0.03, 0.03), st.floats(-0.06, 0.02), st.floats(-math.pi, math.pi))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(sorted(TABLES)), st.lists(near_contact, min_size=1, max_size=6))
def test_vectorized_equals_loop(name, poses):
    t = TABLES[name]
    got = detect_pairs(t, np.array(poses), TOL)
    for pose, found in zip(poses, got, strict=True):
        sure, amb = reference(t, pose, TOL)
        assert sure <= set(found), (pose, sure - set(found))
        assert set(found) <= sure | amb, (pose, set(found) - sure - amb)


def test_vectorized_equals_loop_random_batch():
    rng = np.random.default_rng(11)
    t = TABLES["hole"]
    poses = np.column_stack([rng.normal(0, 0.001, 200), rng.uniform(-0.052, 0.003, 200), rng.normal(0, 0.05, 200)])
    got = detect_pairs(t, poses, TOL)
    assert sum(map(len, got)) > 200  # the sample really is near contact
    for pose, found in zip(poses, got, strict=True):
        sure, amb = reference(t, pose, TOL)
        assert sure <= set(found) <= sure | amb


def _local_overlap(t, pose, point, radius=1e-4):
    """Area of moving ∩ fixed within a small disk around a world point (0 if they only touch)."""
    moving = shapely.Polygon(t.world_moving_vertices(np.array([pose]))[0])
    disk = shapely.Point(point).buffer(radius, quad_segs=32)
    fixed = shapely.union_all([shapely.Polygon(b.polygon) for b in t.scene.fixed])
    return shapely.intersection(shapely.intersection(moving, fixed), disk).area / (math.pi * radius**2)


def _place(a, w, theta):
    r = rot(theta, a)
    return [w[0] - r[0], w[1] - r[1], theta]


@pytest.mark.parametrize("name", ["uslot", "lpeg"])
def test_exact_ve_and_vv_applicability_match_shapely(name):
    # A moving vertex exactly on a fixed edge midpoint (ve) or on a fixed vertex (vv), random
    # theta: the exact contact is reported iff the parts do not overlap near the point
    # (reflex vertices: never a ve; vv only when the other cone fits in the notch).
    rng = np.random.default_rng(5)
    t = TABLES[name]
    exact = Tolerances(ve=1e-7, vv=1e-7, ee_angle=1e-14, ee_offset=1e-7)

    def raw(pose):
        return set(detect_pairs(t, [pose], exact, foot_slack=1e-7, angle_slack=1e-7)[0])

    seen = {True: 0, False: 0}
    for theta in rng.uniform(-math.pi, math.pi, 40):
        for i in range(len(t.mv)):
            for j in np.flatnonzero(~t.fe_seam):
                mid = 0.5 * (t.fv[t.f_start[j]] + t.fv[t.f_end[j]])
                pose = _place(t.mv[i], mid, theta)
                overlap = _local_overlap(t, pose, mid)
                if 1e-6 < overlap < 1e-3:
                    continue  # within a hair of the applicability boundary
                has = Contact("ve", t.mv_names[i], t.fe_names[j]) in raw(pose)
                assert has == (overlap <= 1e-6), (theta, i, j, overlap)
                seen[has] += 1
            for j in np.flatnonzero(~t.fv_seam):
                pose = _place(t.mv[i], t.fv[j], theta)
                overlap = _local_overlap(t, pose, t.fv[j])
                if 1e-6 < overlap < 1e-3:
                    continue
                has = Contact("vv", t.mv_names[i], t.fv_names[j]) in raw(pose)
                assert has == (overlap <= 1e-6), (theta, i, j, overlap)
                seen[has] += 1
    assert seen[True] > 50 and seen[False] > 300, seen
    # true_contacts reports the same pairs (reduced) at such poses
    pose = _place(t.mv[0], t.fv[1], 0.3)
    assert true_contacts(t, [pose])[0] <= raw(pose)
