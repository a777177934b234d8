"""The test vectors T1-T9 of cspace-math.md 2.1, through feature_for."""

import numpy as np
import pytest

from apo_contacts.contacts import Contact as C
from apo_cspace.features import InfeasibleContactSet, feature_for
from apo_cspace.numeric import project_numeric

T3 = [C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2")]
ATOL = 1e-6  # the note's numbers have 6-7 digits


def test_t1_ve_facet_on_chamfer(chamfer):
    f = feature_for(chamfer, [C("ve", "peg/v0", "left/e2")])
    assert f.kind == "facet-ve" and f.dimension == 2 and f.param_names == ("p", "theta")
    q = f.point([[0.3, 0.2]])
    assert np.allclose(q, [[-0.829404, 1.870935, 0.2]], atol=ATOL)
    assert abs(f.residual(q)[0, 0]) < 1e-12
    o = np.array([[-0.799404, 1.850935, 0.2]])
    assert f.residual(o)[0, 0] == pytest.approx(0.0070711, abs=ATOL)
    assert f.params(o)[0] == pytest.approx([0.2646447, 0.2], abs=ATOL)
    proj = f.project(o)
    assert np.allclose(proj, [[-0.804404, 1.845935, 0.2]], atol=ATOL)
    assert np.hypot(*(o - proj)[0, :2]) == pytest.approx(0.0070711, abs=ATOL)
    assert abs(np.dot((o - proj)[0, :2], [np.cos(3 * np.pi / 4), np.sin(3 * np.pi / 4)])) < 1e-12
    # The in-slice projection is not the 3-D nearest point (which the numeric projection finds).
    near = project_numeric(chamfer, f.contacts, o).poses
    assert np.allclose(near, [[-0.80342, 1.84692, 0.19875]], atol=2e-5)
    # Applicability [-pi/4, pi/4] and p in [0, L].
    eps = 1e-4
    th = np.array([-np.pi / 4 + eps, -np.pi / 4 - eps, np.pi / 4 - eps, np.pi / 4 + eps])
    m = f.validity(np.column_stack([np.full(4, 0.3), th]))
    assert np.all(m[[0, 2]] > 0) and np.all(m[[1, 3]] < 0)
    length = 0.7071068
    m = f.validity(np.array([[eps, 0.0], [-eps, 0.0], [length - eps, 0.0], [length + eps, 0.0]]))
    assert np.all(m[[0, 2]] > 0) and np.all(m[[1, 3]] < 0)


@pytest.mark.parametrize("rotated", [False, True])
def test_t2_ladder_class1(ladder, ladder_rotated, rotated):
    table = ladder_rotated if rotated else ladder
    f = feature_for(table, [C("ve", "peg/v0", "l/e2"), C("ve", "peg/v3", "l/e3")])
    assert f.kind == "edge-class1" and f.dimension == 1
    shift = np.pi / 6 if rotated else 0.0
    q = f.point([[0.3 + shift]])
    want = [2.236105, 1.683808] if rotated else [1.546377, 2.206193]
    assert np.allclose(q[0, :2], want, atol=ATOL)
    assert np.allclose(f.p_values(q[:, :2], q[:, 2])[0], [8.817919, 3.821346], atol=ATOL)
    assert np.allclose(f.determinant([0.3 + shift]), -1.0)
    assert np.max(np.abs(f.residual(q))) < 1e-12
    ends = f.point(np.array([[shift], [np.pi / 2 + shift]]))
    assert np.allclose(f.p_values(ends[:, :2], ends[:, 2])[[0, 1], [0, 1]], [10.0, 0.0], atol=1e-12)
    m = f.validity(np.array([[shift + 1e-4], [shift - 1e-4], [np.pi / 2 + shift - 1e-4], [np.pi / 2 + shift + 1e-4]]))
    assert np.all(m[[0, 2]] > 0) and np.all(m[[1, 3]] < 0)


def test_t3_class3_two_point_contact(hole):
    f = feature_for(hole, T3)
    assert f.kind == "edge-class3"
    q = f.point([[0.2]])
    assert np.allclose(q, [[-0.177405, -0.011129, 0.2]], atol=ATOL)
    p = dict(zip([str(g.contact) for g in f.geoms], f.p_values(q[:, :2], q[:, 2])[0], strict=True))
    assert p["ve:peg/v1|right/e3"] == pytest.approx(1.772593, abs=ATOL)
    assert p["ev:peg/e3|left/v2"] == pytest.approx(1.785935, abs=ATOL)
    assert abs(f.determinant([0.2])[0]) == pytest.approx(np.sin(0.2), abs=1e-12)  # sign: row order
    th = np.linspace(0.11, 0.58, 9)
    x = 1.2 - np.cos(th) - 2 * np.sin(th)
    y = (1 - np.cos(th) * (1.2 + x)) / np.sin(th)
    assert np.allclose(f.point(th[:, None])[:, :2], np.column_stack([x, y]), atol=1e-12)
    # Valid theta in [0.102822, 0.585686]; the ends are p_ev = 0 and p_ve = 0.
    m = f.validity(np.array([[0.1028], [0.1029], [0.5856], [0.5858]]))
    assert m[0] < 0 < m[1] and m[3] < 0 < m[2]
    assert np.allclose(f.point([[0.1028218367]])[0, :2], [0.0, -1.886796], atol=ATOL)
    assert np.allclose(f.point([[0.5856855]])[0, :2], [-0.738875, 1.113896], atol=ATOL)


def test_t3_upper_end_vertex(hole):
    v = feature_for(hole, [C("ev", "peg/e3", "left/v2"), C("vv", "peg/v1", "right/v3")])
    assert v.kind == "vertex" and v.dimension == 0 and v.params(np.zeros((2, 3))).shape == (2, 0)
    assert np.allclose(v.q, [-0.738875, 1.113896, 0.5856855], atol=ATOL)
    assert np.max(np.abs(v.residual(v.q))) < 1e-9
    assert v.validity(v.q)[0] >= -1e-9


def test_t3_lower_end_vertex_meets_wedge(hole):
    v = feature_for(hole, [C("ve", "peg/v1", "right/e3"), C("vv", "peg/v3", "left/v2")])
    assert np.allclose(v.q, [0.0, -1.886796, 0.102822], atol=ATOL)


def test_t4_class2(hole):
    f = feature_for(hole, [C("ev", "peg/e0", "right/v3"), C("ev", "peg/e3", "left/v2")])
    assert f.kind == "edge-class2"
    q = f.point([[np.pi / 4]])
    assert np.allclose(q[0, :2], [-0.707107, 0.921320], atol=ATOL)
    assert np.allclose(f.p_values(q[:, :2], q[:, 2])[0], [1.697056, 2.302944], atol=ATOL)
    assert abs(f.determinant([np.pi / 4])[0]) == pytest.approx(1.0)
    assert f.validity(q)[0] > 0


def test_t5_parallel_ev_ev_is_rejected(hole):
    with pytest.raises(InfeasibleContactSet, match="validity"):
        feature_for(hole, [C("ev", "peg/e3", "left/v2"), C("ev", "peg/e1", "right/v3")])


def test_t6_vv_circle(hole):
    f = feature_for(hole, [C("vv", "peg/v0", "left/v2")])
    assert f.kind == "edge-vv"
    q = f.point([[0.4]])
    assert np.allclose(q[0, :2], [-1.057776, 2.231540], atol=ATOL)
    # equals the ve+ve solution with the two block edges that meet at b1
    g = feature_for(hole, [C("ve", "peg/v0", "left/e1"), C("ve", "peg/v0", "left/e2")])
    assert np.allclose(g.point([[0.4]]), q, atol=1e-12)


def test_t7_ee_class0(hole):
    f = feature_for(hole, [C("ee", "peg/e0", "right/e2")])
    assert f.kind == "edge-class0" and f.param_names == ("p",) and f.theta == pytest.approx(0.0, abs=1e-12)
    p = np.array([0.0, 3.0, 10.8])
    assert np.allclose(f.point(p[:, None]), np.column_stack([11 - p, np.full(3, 2.0), np.zeros(3)]), atol=1e-12)
    m = f.validity(np.array([[1e-4], [-1e-4], [10.8 - 1e-4], [10.8 + 1e-4]]))
    assert np.all(m[[0, 2]] > 0) and np.all(m[[1, 3]] < 0)
    # Projection replaces theta by theta_ee (on the pose's 2 pi branch) and keeps the in-line p.
    o = np.array([[5.0, 2.3, 0.01], [5.0, 2.3, 2 * np.pi + 0.01]])
    assert np.allclose(f.params(o)[:, 0], 6.0)
    assert np.allclose(f.project(o), [[5.0, 2.0, 0.0], [5.0, 2.0, 2 * np.pi]], atol=1e-12)


def test_t9_diagonal_wedge(hole):
    f = feature_for(hole, [C("ve", "peg/v3", "left/e1"), C("ve", "peg/v1", "right/e3")])
    assert f.kind == "edge-parallel" and f.dimension == 1
    assert f.theta == pytest.approx(0.102822, abs=ATOL)
    assert np.cos(f.theta) + 2 * np.sin(f.theta) == pytest.approx(1.2, abs=1e-12)
    q = f.point(np.linspace(0, 3, 4)[:, None])
    assert np.allclose(q[:, 0], 0.0, atol=1e-12) and np.all(np.abs(f.residual(q)) < 1e-12)
    # The valid part runs down from T3's lower end (TL at b1).
    ys = np.array([-1.886796 + 1e-3, -1.886796 - 1e-3])
    m = f.validity(np.column_stack([np.zeros(2), ys, np.full(2, f.theta)]))
    assert m[0] < 0 < m[1]
