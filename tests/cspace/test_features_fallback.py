"""Where the contacts' applicability intervals only touch, vertices are ruled out without the numeric fallback."""

import numpy as np
import pytest

from apo_contacts.contacts import Contact as C
from apo_contacts.features import FeatureTable
from apo_cspace.features import InfeasibleContactSet, factory, feature_for
from apo_cspace.features.base import wrap
from apo_cspace.features.vertex import Vertex
from apo_cspace.numeric import project_numeric
from apo_cspace.synth import load_builtin

# Peg corner v0 on the floor and on the left wall (intervals meeting at theta = 0) and the
# peg's right side on the right block's corner: the three meet only at a tilted pose.
TOUCHING = [C("ev", "peg/e1", "right/v3"), C("ve", "peg/v0", "floor/e2"), C("ve", "peg/v0", "left/e1")]


class _Arc:
    def __init__(self, centre, half):
        self.centre, self.half = centre, half


def test_common_arcs_of_touching_disjoint_and_full_intervals():
    touching = factory._common_arcs([_Arc(0.5, 0.5), _Arc(-0.5, 0.5)], 1e-9)
    assert len(touching) == 1 and touching[0] == pytest.approx((-1e-9, 1e-9), abs=1e-15)
    assert factory._common_arcs([_Arc(0.5, 0.2), _Arc(-0.5, 0.2)], 1e-9) == []
    [(lo, hi)] = factory._common_arcs([_Arc(3.0, 0.5), _Arc(-3.0, 0.5)], 0.0)  # across theta = pi
    assert wrap(lo) == pytest.approx(-3.5 + 2 * np.pi) and hi - lo == pytest.approx(3.5 - (2 * np.pi - 3.5))
    assert factory._common_arcs([_Arc(0.0, np.pi), _Arc(None, None)], 0.0) is None


@pytest.fixture(scope="module")
def peg():
    return FeatureTable(load_builtin("peg-in-hole")[0])


def test_touching_intervals_rule_out_what_the_fallback_would_find(peg, monkeypatch):
    calls = []
    monkeypatch.setattr(factory, "_numeric_candidates", lambda *a: calls.append(a) or [])
    with pytest.raises(InfeasibleContactSet, match="validity"):
        feature_for(peg, TOUCHING)
    assert not calls
    # Gauss-Newton from all round the circle: whatever it reaches is outside the validity range.
    seeds = np.column_stack([np.zeros((72, 2)), np.linspace(-np.pi, np.pi, 72, endpoint=False)])
    num = project_numeric(peg, frozenset(TOUCHING), seeds)
    q = num.poses[num.converged]
    assert len(q)
    geoms = [factory.contact_geometry(peg, c) for c in sorted(TOUCHING)]
    q[:, 2] = wrap(q[:, 2])
    assert np.max(Vertex(peg, frozenset(TOUCHING), geoms, q).margin_on(q)) < -factory.VALID_SLACK
