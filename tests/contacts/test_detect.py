"""Contact detection on hand-checked poses: each kind at its thresholds, seams, extents."""

import math

import numpy as np
import pytest
from contacts_support import PEG_IN_HOLE, make_table

from apo_contacts.contacts import Contact
from apo_contacts.detect import default_angle_slack, detect_contacts, detect_pairs, true_contacts
from apo_contacts.scene import Tolerances

TOL = Tolerances(**PEG_IN_HOLE["tolerances"])


def place(a, w, theta):
    """Pose putting body point a at world point w with angle theta."""
    c, s = math.cos(theta), math.sin(theta)
    return [w[0] - (c * a[0] - s * a[1]), w[1] - (s * a[0] + c * a[1]), theta]


def pairs_at(table, pose, **kw):
    return set(detect_pairs(table, [pose], TOL, **kw)[0])


def C(kind, m, f):
    return Contact(kind, m, f)


# ---- the formats.md peg-in-hole scene --------------------------------------------------


def test_seam_flags_of_the_spec_scene(hole):
    seams_v = {n for n, s in zip(hole.fv_names, hole.fv_seam, strict=True) if s}
    seams_e = {n for n, s in zip(hole.fe_names, hole.fe_seam, strict=True) if s}
    assert {"left/v1", "left/v0"} <= seams_v
    assert seams_e == {"left/e0", "right/e0"}


def test_rectangular_peg_flush_in_the_corner(hole):
    # Bottom flush on the floor, left side flush on the wall: two ee contacts (the ve of the
    # corner vertex on the wall is implied by the side's ee).
    pose = [-0.0005, -0.05, 0.0]
    expect = {C("ee", "peg/e0", "floor/e2"), C("ee", "peg/e3", "left/e1")}
    assert true_contacts(hole, [pose])[0] == expect
    assert detect_contacts(hole, [pose], TOL)[0] == expect
    raw = pairs_at(hole, pose)
    assert C("ve", "peg/v0", "left/e1") in raw and C("ve", "peg/v0", "floor/e2") in raw


def test_spec_example_ee_plus_ve():
    # A peg narrower at the top: flush on the floor, its corner on the wall, side free: {ee, ve}.
    # (Tapered enough that the side's offset from the wall exceeds ee_offset mid-overlap.)
    data = dict(PEG_IN_HOLE)
    data["moving"] = {"name": "peg", "polygon": [[-0.01, 0.0], [0.01, 0.0], [0.006, 0.06], [-0.006, 0.06]]}
    table = make_table(data)
    pose = [-0.0005, -0.05, 0.0]
    expect = {C("ee", "peg/e0", "floor/e2"), C("ve", "peg/v0", "left/e1")}
    assert true_contacts(table, [pose])[0] == expect
    assert detect_contacts(table, [pose], TOL)[0] == expect


def test_seams_make_no_contacts(hole):
    seam_names = {n for n, s in zip(hole.fv_names, hole.fv_seam, strict=True) if s}
    seam_names |= {n for n, s in zip(hole.fe_names, hole.fe_seam, strict=True) if s}
    # Peg corner exactly in the hole's bottom corner (a seam vertex), a few tilts and offsets.
    for theta in (0.0, 0.001, -0.001, 0.05):
        for dx in (0.0, 0.0003, -0.0003):
            pose = place([-0.01, 0.0], [-0.0105 + dx, -0.05 + dx], theta)
            for c in pairs_at(hole, pose) | true_contacts(hole, [pose])[0]:
                assert c.fixed not in seam_names, c


def test_free_pose_has_no_contacts(hole):
    assert detect_pairs(hole, [[0.0, 0.05, 0.0], [0.5, 0.5, 1.0]], TOL) == [[], []]


def test_two_point_contact_in_the_hole(hole):
    # Tilted peg: its bottom-right corner v1 on the right wall, its left side e3 on the left
    # block's top corner (-0.0105, 0): a class-3 two-point contact, closed form.
    theta = 0.02
    c, s = math.cos(theta), math.sin(theta)
    tx = 0.0105 - 0.01 * c
    a = (-0.01 * c - 0.06 * s, -0.01 * s + 0.06 * c)  # R(theta) v3
    ty = 0.0 - a[1] + (c / s) * (-0.0105 - tx - a[0])
    want = frozenset({C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2")})
    assert true_contacts(hole, [[tx, ty, theta]])[0] == want
    # With tracker-noise tolerances a 0.02 rad tilt is inside the ee band of both walls, so the
    # reduced detected set is a (false) ee set; the true pairs are among the raw ones.
    assert want <= set(detect_pairs(hole, [[tx, ty, theta]], TOL)[0])


# ---- each kind at its thresholds -------------------------------------------------------

# The right block's top edge right/e2 runs from (0.1, 0) to (0.0105, 0); its end vertex right/v3.
TOP = "right/e2"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_ve_distance_threshold(hole, sign):
    theta = 0.3  # beyond the ee band, so only v0 is near the top edge
    for f, present in ((0.999, True), (1.001, False)):
        pose = place([-0.01, 0.0], [0.05, sign * f * TOL.ve], theta)
        assert (C("ve", "peg/v0", TOP) in pairs_at(hole, pose)) is present


def test_ve_foot_extent(hole):
    theta = 0.3
    slack = TOL.ve
    for beyond, present in ((0.5 * slack, True), (1.5 * slack, False), (-0.001, True)):
        pose = place([-0.01, 0.0], [0.0105 - beyond, 0.0], theta)
        assert (C("ve", "peg/v0", TOP) in pairs_at(hole, pose)) is present
    # At the far end of the edge (foot p = L + 0.5 slack) too.
    pose = place([-0.01, 0.0], [0.1 + 0.5 * slack, 0.0], theta)
    assert C("ve", "peg/v0", TOP) in pairs_at(hole, pose)
    # Exact: the foot must be on the edge.
    assert C("ve", "peg/v0", TOP) not in true_contacts(hole, [place([-0.01, 0.0], [0.0105 - 1e-6, 1e-9], 0.3)])[0]


def test_ve_applicability_with_angle_slack(hole):
    slack = default_angle_slack(TOL)
    assert slack == pytest.approx(math.acos(1 - TOL.ee_angle))
    # v0's outgoing edge e0 dips below the top edge line by -theta.
    for theta, present in ((-(slack - 0.01), True), (-(slack + 0.01), False), (0.5, True), (math.pi / 2 - 0.01, True)):
        pose = place([-0.01, 0.0], [0.05, 0.0], theta)
        assert (C("ve", "peg/v0", TOP) in pairs_at(hole, pose)) is present, theta
    # Strict in the ground truth: a slightly dipping edge is a penetration, not a ve contact.
    pose = place([-0.01, 0.0], [0.05, 0.0], -0.01)
    assert C("ve", "peg/v0", TOP) not in true_contacts(hole, [pose])[0]
    pose = place([-0.01, 0.0], [0.05, 0.0], 0.01)
    assert true_contacts(hole, [pose])[0] == {C("ve", "peg/v0", TOP)}


def _ev_pose(p, h, theta):
    # Fixed vertex right/v3 = (0.0105, 0) at foot p along the peg's bottom edge e0, distance h outside.
    return place([-0.01 + p, -h], [0.0105, 0.0], theta)


def test_ev_distance_foot_and_applicability(hole):
    want = C("ev", "peg/e0", "right/v3")
    for f, present in ((0.999, True), (1.001, False), (-0.999, True), (-1.001, False)):
        assert (want in pairs_at(hole, _ev_pose(0.01, f * TOL.ve, 0.3))) is present
    for p, present in ((-0.5 * TOL.ve, True), (-1.5 * TOL.ve, False), (0.02 + 0.5 * TOL.ve, True), (0.0215, False)):
        assert (want in pairs_at(hole, _ev_pose(p, 0.0, 0.3))) is present, p
    slack = default_angle_slack(TOL)
    # The fixed top edge leaving right/v3 lies outside e0 iff theta >= 0 (right wall iff theta <= pi/2).
    for theta, present in ((-(slack - 0.01), True), (-(slack + 0.01), False), (math.pi / 2 + slack + 0.01, False)):
        assert (want in pairs_at(hole, _ev_pose(0.01, 0.0, theta))) is present, theta
    assert true_contacts(hole, [_ev_pose(0.01, 0.0, 0.3)])[0] == {want}
    assert true_contacts(hole, [_ev_pose(0.01, 0.0, -0.01)])[0] == frozenset()


def test_ev_reflex_fixed_vertex_is_skipped(uslot):
    # slot/v4 is the reflex bottom-right corner of the U: never an ev contact.
    i = uslot.fv_names.index("slot/v4")
    assert not uslot.fv_convex[i]
    pose = place([0.0, 0.0], [0.0105, -0.05], 3 * math.pi / 4)  # peg bottom edge midpoint on the corner
    assert all(c.fixed != "slot/v4" or c.kind == "vv" for c in pairs_at(uslot, pose))


def test_vv_distance_and_cones(hole):
    want = C("vv", "peg/v0", "right/v3")
    corner = np.array([0.0105, 0.0])
    for f, present in ((0.999, True), (1.001, False)):
        w = corner + f * TOL.vv * np.array([math.cos(1.0), math.sin(1.0)])
        assert (want in pairs_at(hole, place([-0.01, 0.0], w, 0.3))) is present
    # Cones: at theta = pi the peg's left side is flush on the right wall (touching cones);
    # rotating further pushes v0's cone into the block, rotating back clears it.
    for theta, present in ((math.pi - 0.5, True), (math.pi + 0.1, True), (math.pi + 0.5, False), (0.3, True)):
        assert (want in pairs_at(hole, place([-0.01, 0.0], corner, theta))) is present, theta
    assert true_contacts(hole, [place([-0.01, 0.0], corner, 0.3)])[0] == {want}


def test_ee_offset_angle_and_overlap(hole):
    want = C("ee", "peg/e0", TOP)
    for f, present in ((0.999, True), (1.001, False), (-0.999, True)):
        assert (want in pairs_at(hole, [0.05, f * TOL.ee_offset, 0.0])) is present
    # Angle band: rotate about the middle of the overlap so the offset there stays 0.
    for f, present in ((0.999, True), (1.001, False)):
        a = math.acos(1 - f * TOL.ee_angle)
        for theta in (a, -a):
            assert (want in pairs_at(hole, place([0.0, 0.0], [0.05, 0.0], theta))) is present
    # Overlap: the peg's right corner just past / just short of the block's corner.
    for gap, present in ((-1e-6, True), (1e-6, False)):
        pose = [0.0005 - gap, 0.0, 0.0]
        assert (want in pairs_at(hole, pose)) is present
    # Offset measured at the middle of the overlap: tilted peg overhanging the block edge.
    theta = 0.05
    pose = place([0.005, 0.0], [0.0105 + 0.0025, 0.0], theta)  # overlap is [0.0105, ~0.0155]
    assert want in pairs_at(hole, pose)
    assert true_contacts(hole, [[0.05, 0.0, 0.0]])[0] == {want}


def test_theta_wraps(hole):
    pose = [0.05, 0.0, 0.0]
    base = detect_pairs(hole, [pose], TOL)[0]
    for k in (-2, 1, 3):
        assert detect_pairs(hole, [[0.05, 0.0, 2 * math.pi * k]], TOL)[0] == base


def test_shapes_and_input_checks(hole):
    assert detect_pairs(hole, np.zeros((0, 3)), TOL) == []
    assert len(detect_pairs(hole, [0.05, 0.0, 0.0], TOL)) == 1  # one pose as a flat triple
    with pytest.raises(ValueError):
        detect_pairs(hole, np.zeros((2, 2)), TOL)
    with pytest.raises(ValueError):
        detect_pairs(hole, [[0.0, 0.0, np.inf]], TOL)
    assert detect_pairs(hole, [[0.05, 0.0, 0.0]]) == detect_pairs(hole, [[0.05, 0.0, 0.0]], TOL)
    loose = detect_pairs(hole, [[0.05, 0.0015, 0.0]], {"ve": 0.002, "ee_offset": 0.002})[0]
    assert loose == detect_pairs(hole, [[0.05, 0.0015, 0.0]], Tolerances(ve=0.002, ee_offset=0.002))[0]
    assert Contact("ee", "peg/e0", "right/e2") in loose


def test_chunked_equals_unchunked(hole, monkeypatch):
    import apo_contacts.detect as det

    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.normal(0, 0.001, 300), rng.uniform(-0.05, 0.002, 300), rng.normal(0, 0.02, 300)])
    ref = det.detect_pairs(hole, poses, TOL)
    monkeypatch.setattr(det, "CHUNK_ELEMENTS", 50)
    assert det.detect_pairs(hole, poses, TOL) == ref


def test_reflex_moving_vertex():
    from contacts_support import L_PEG

    from apo_contacts.collision import penetration_depth

    t = make_table(L_PEG)
    assert not t.m_convex[3]
    # Upside down, the L's notch (v3) sits on the left block's top-right corner: both notch
    # edges flush on the block (two ee), the vv is among the raw pairs, nothing penetrates.
    pose = place(t.mv[3], [-0.0105, 0.0], math.pi)
    assert penetration_depth(t, [pose])[0] < 1e-15
    assert true_contacts(t, [pose])[0] == {C("ee", "peg/e2", "left/e2"), C("ee", "peg/e3", "left/e1")}
    assert C("vv", "peg/v3", "left/v2") in pairs_at(t, pose)
    for theta, present in ((math.pi + 0.05, True), (math.pi + 0.5, False), (math.pi - 0.5, False)):
        assert (C("vv", "peg/v3", "left/v2") in pairs_at(t, place(t.mv[3], [-0.0105, 0.0], theta))) is present
    # A reflex vertex never makes a ve contact, even exactly on an edge.
    pose = place(t.mv[3], [-0.05, 0.0], math.pi)
    assert all(c.moving != "peg/v3" or c.kind != "ve" for c in pairs_at(t, pose))
