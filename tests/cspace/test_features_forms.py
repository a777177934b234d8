"""The edge classes have the paper's functional forms (eqs 18-21), checked by least squares in rotated worlds.

Like the note (1.4): fit 60 theta samples of x(theta) and y(theta) with each class's form; the right
form fits to machine precision, the other forms do not.
"""

import numpy as np
import pytest
from cspace_scenes import LEFT, PEG, RIGHT, make_table

from apo_contacts.contacts import Contact as C
from apo_cspace.features import feature_for


def _world(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    shift = rng.uniform(-3, 3, 2)
    move = lambda poly: (np.asarray(poly, dtype=float) @ rot.T + shift)  # noqa: E731
    return make_table(PEG, {"left": move(LEFT), "right": move(RIGHT)}), a


def _basis(form, th, det):
    s, c = np.sin(th), np.cos(th)
    if form == 1:
        return np.column_stack([np.ones_like(th), s, c]), None
    if form == 2:
        return np.column_stack([np.ones_like(th), s, c, c * s, s * s]), None
    # class 3: x D = (k0 + k1 s + k2 c) D + k3 + k4 s + k5 c, D known
    return np.column_stack([det, s * det, c * det, np.ones_like(th), s, c]), det


def _fit_residual(feat, form, th):
    q = feat.point(th[:, None])
    det = feat.determinant(th) if hasattr(feat, "determinant") else np.ones_like(th)
    basis, scale = _basis(form, th, det)
    worst = 0.0
    for k in (0, 1):
        y = q[:, k] * (scale if scale is not None else 1.0)
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        worst = max(worst, float(np.max(np.abs(basis @ coef - y))))
    return worst


CASES = [
    ("edge-class1", [C("ve", "peg/v1", "right/e3"), C("ve", "peg/v0", "left/e2")], 1),
    ("edge-vv", [C("vv", "peg/v0", "left/v2")], 1),
    ("edge-class2", [C("ev", "peg/e0", "right/v3"), C("ev", "peg/e3", "left/v2")], 2),
    ("edge-class3", [C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2")], 3),
]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("kind, contacts, form", CASES, ids=[c[0] for c in CASES])
def test_edge_has_its_class_form(seed, kind, contacts, form):
    table, a = _world(seed)
    feat = feature_for(table, contacts)
    assert feat.kind == kind
    th = a + np.linspace(0.15, 0.55, 60)  # inside the class-3 range, away from its pole
    assert _fit_residual(feat, form, th) < 1e-10
    for other in {1, 2} - {form}:
        if not (form == 1 and other == 2):  # class 1 is a special case of the class-2 form
            assert _fit_residual(feat, other, th) > 1e-6


def test_class0_is_a_straight_line_at_theta_ee():
    table, a = _world(3)
    feat = feature_for(table, [C("ee", "peg/e0", "right/e2")])
    q = feat.point(np.linspace(0, 10, 7)[:, None])
    assert np.allclose(q[:, 2], q[0, 2]) and np.isclose(np.cos(q[0, 2] - a), 1.0)  # theta_ee = world rotation
    d = np.diff(q[:, :2], axis=0)
    assert np.allclose(d / np.linalg.norm(d, axis=1)[:, None], d[0] / np.linalg.norm(d[0]))
