"""Penetration depth and collision: hand-checked poses, seams, non-convex parts, shapely."""

import math

import numpy as np
import pytest
import shapely
from contacts_support import L_PEG, PEG_IN_HOLE, U_SLOT, make_table
from hypothesis import given, settings
from hypothesis import strategies as st

from apo_contacts.collision import collides, penetration_depth

TABLES = {"hole": make_table(PEG_IN_HOLE), "uslot": make_table(U_SLOT), "lpeg": make_table(L_PEG)}


def place(a, w, theta):
    c, s = math.cos(theta), math.sin(theta)
    return [w[0] - (c * a[0] - s * a[1]), w[1] - (s * a[0] + c * a[1]), theta]


@pytest.mark.parametrize("name", sorted(TABLES))
def test_axis_aligned_penetrations(name):
    t = TABLES[name]
    poses = [
        [0.0, -0.05 - 0.0002, 0.0],  # into the floor / slot bottom
        [0.0, -0.05 - 0.003, 0.0],  # deeper, still the vertices' depth
        [-0.0005 - 0.0004, -0.03, 0.0],  # into the left wall
        [0.0005 + 0.0001, -0.03, 0.0],  # into the right wall
        [0.05, -0.0007, 0.0],  # on top of the right block, sunk in
    ]
    np.testing.assert_allclose(penetration_depth(t, poses), [0.0002, 0.003, 0.0004, 0.0001, 0.0007], rtol=1e-9)
    assert collides(t, poses).all()


@pytest.mark.parametrize("name", sorted(TABLES))
def test_touching_poses_are_zero(name):
    t = TABLES[name]
    poses = [
        [0.0, -0.05, 0.0],  # flush on the floor
        [-0.0005, -0.05, 0.0],  # flush in the corner: two ee
        [0.0005, -0.02, 0.0],  # flush on the right wall
        [0.05, 0.0, 0.0],  # flush on the right block's top
        place([-0.01, 0.0], [0.0105, 0.0], 0.3),  # vertex on the block's corner
        place([-0.01, 0.0], [0.05, 0.0], 0.3),  # vertex on the top edge
        [0.0, 0.01, 0.0],  # free
    ]
    d = penetration_depth(t, poses)
    assert np.all(d < 1e-15), d
    assert not collides(t, poses).any()


def test_tilted_corner_into_wall():
    t = TABLES["hole"]
    # v1 = (0.01, 0) pushed 0.2 mm into the right wall, peg tilted: depth is that vertex's.
    pose = place([0.01, 0.0], [0.0105 + 0.0002, -0.03], 0.02)
    assert penetration_depth(t, [pose])[0] == pytest.approx(0.0002, rel=1e-9)


def test_fixed_vertex_inside_moving_part():
    t = TABLES["hole"]
    # The peg's bottom edge pushed down onto the right block's corner, tilted: only the fixed
    # vertex (0.0105, 0) is inside the peg, 0.3 mm from the bottom edge.
    theta = 0.3
    pose = place([0.0, 0.0003], [0.0105, 0.0], theta)
    d = penetration_depth(t, [pose])[0]
    assert d == pytest.approx(0.0003, rel=1e-9)


def test_non_convex_inner_corner():
    t = TABLES["uslot"]
    # Bottom-right peg vertex pushed past the slot's inner bottom-right corner, 0.1 mm past the
    # wall and 0.3 mm past the bottom: it is inside both arms, nearest boundary point the corner.
    poses = [[0.0005 + 0.0001, -0.05 - 0.0003, 0.0], [0.0005 + 0.0001, -0.049, 0.0]]
    want = [math.hypot(0.0001, 0.0003), 0.0001]
    np.testing.assert_allclose(penetration_depth(t, poses), want, rtol=1e-9)
    # Seams do not count as surfaces: the 3-part hole gives the same depths as the U-slot.
    np.testing.assert_allclose(penetration_depth(TABLES["hole"], poses), want, rtol=1e-9)


def test_crossing_without_vertices_inside():
    data = {
        "name": "cross",
        "moving": {"name": "bar", "polygon": [[-0.001, -0.03], [0.001, -0.03], [0.001, 0.03], [-0.001, 0.03]]},
        "fixed": [{"name": "rail", "polygon": [[-0.1, 0.0], [0.1, 0.0], [0.1, 0.0015], [-0.1, 0.0015]]}],
    }
    t = make_table(data)
    d = penetration_depth(t, [[0.0, 0.0, 0.0], [0.0, 0.0, 0.2], [0.0, 0.05, 0.0], [0.0, 0.0315, 0.0]])
    assert d[0] == pytest.approx(0.0015, rel=1e-9)  # overlap 2 x 1.5 mm: its width
    assert 0.0014 < d[1] < 0.0016
    assert d[2] == 0.0 and d[3] == 0.0  # free; touching the rail's top with the bar's end



def test_overlap_with_every_vertex_on_the_boundary():
    # A bar exactly as thick as the rail, lying in it: no vertex of either part is strictly
    # inside the other and no edges cross properly, yet the interiors overlap (2 x 1.5 mm).
    # Touching-only poses (flush on top, end to end) stay 0.
    data = {
        "name": "inlay",
        "moving": {"name": "bar", "polygon": [[-0.001, 0.0], [0.001, 0.0], [0.001, 0.0015], [-0.001, 0.0015]]},
        "fixed": [{"name": "rail", "polygon": [[-0.1, 0.0], [0.1, 0.0], [0.1, 0.0015], [-0.1, 0.0015]]}],
    }
    t = make_table(data)
    d = penetration_depth(t, [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.0015, 0.0], [0.101, 0.0, 0.0]])
    assert d[0] == pytest.approx(0.0015, rel=1e-9) and d[1] == pytest.approx(0.0015, rel=1e-9)
    assert d[2] == 0.0 and d[3] == 0.0

def _reference(t, pose):
    """Per-pose shapely loop: (vertex depth, overlap area)."""
    moving = shapely.Polygon(t.world_moving_vertices(np.array([pose]))[0])
    fixed = shapely.union_all([shapely.Polygon(b.polygon) for b in t.scene.fixed])
    depth = 0.0
    for v in shapely.get_coordinates(moving)[:-1]:
        p = shapely.Point(v)
        if fixed.contains(p):
            depth = max(depth, fixed.boundary.distance(p))
    for v in shapely.get_coordinates(fixed.boundary):
        p = shapely.Point(v)
        if moving.contains(p):
            depth = max(depth, moving.boundary.distance(p))
    return depth, moving.intersection(fixed).area


poses_near = st.tuples(st.floats(-0.002, 0.002), st.floats(-0.052, 0.002), st.floats(-0.1, 0.1))


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(TABLES)), st.lists(poses_near, min_size=1, max_size=8))
def test_matches_shapely_reference(name, poses):
    t = TABLES[name]
    d = penetration_depth(t, np.array(poses))
    for pose, got in zip(poses, d, strict=True):
        depth, area = _reference(t, pose)
        if depth > 0:
            assert got == pytest.approx(depth, rel=1e-9, abs=1e-15)
        else:
            assert got <= 0.0015 + 1e-12  # only a crossing backstop may add depth
        if area > 1e-12:
            assert got > 0, (pose, area)
        if got > 1e-9:
            assert area > 0, (pose, got)


def test_hole_and_uslot_agree_on_random_poses():
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.normal(0, 0.002, 300), rng.uniform(-0.06, 0.01, 300), rng.normal(0, 0.1, 300)])
    a = penetration_depth(TABLES["hole"], poses)
    b = penetration_depth(TABLES["uslot"], poses)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-15)
    assert 0.2 < np.mean(a > 0) < 0.95


def test_tol_and_shapes():
    t = TABLES["hole"]
    pose = [0.0, -0.05 - 5e-7, 0.0]
    assert not collides(t, [pose])[0]
    assert collides(t, [pose], tol=1e-7)[0]
    assert penetration_depth(t, np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError):
        penetration_depth(t, np.zeros((3, 2)))
    with pytest.raises(ValueError):
        penetration_depth(t, [[np.nan, 0.0, 0.0]])


@pytest.mark.parametrize("name", ["hole", "uslot"])
def test_separation_prefilter_is_a_bound(name):
    # Poses the numpy separating-axis test settles (crossing depth 0 without GEOS) must overlap
    # the fixed parts by less than SEPARATED_AREA; touching poses must be settled by it.
    from apo_contacts.collision import SEPARATED_AREA, _separated, _shapes

    t = TABLES[name]
    sat = _shapes(t).sat
    assert sat is not None
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.normal(0, 0.002, 400), rng.uniform(-0.06, 0.01, 400), rng.normal(0, 0.1, 400)])
    poses = np.r_[poses, [[0.0, -0.05, 0.0], [-0.0005, -0.05, 0.0], [0.0005, -0.02, 0.0], [0.05, 0.0, 0.0],
                          place([-0.01, 0.0], [0.0105, 0.0], 0.3), place([-0.01, 0.0], [0.05, 0.0], 0.3)]]
    fixed = shapely.union_all([shapely.Polygon(b.polygon) for b in t.scene.fixed])
    area = shapely.area(shapely.intersection(shapely.polygons(t.world_moving_vertices(poses)), fixed))
    sep = _separated(sat, poses, t.world_moving_vertices(poses))
    assert not np.any(sep & (area > SEPARATED_AREA))
    assert np.all(sep[-6:])
    assert 0.1 < np.mean(sep) < 0.9


def test_separation_prefilter_needs_a_convex_moving_part():
    from apo_contacts.collision import _shapes

    assert _shapes(TABLES["lpeg"]).sat is None


def test_convex_pieces_keep_a_toothed_block_whole():
    """The separating-axis pieces of a block with 2 mm teeth on its far side: they tile it,
    each is convex, and the teeth come off alone (ear clipping of the smallest ear first,
    then Hertel-Mehlhorn merging), so only the body's piece reaches the block's contact side
    (the plain ear fan gave 16 of 17 slivers reaching it, each tested at every pose)."""
    from apo_contacts.polygons import ccw, convex_pieces, is_convex

    side = [[-0.1 - 0.002 * (j % 2 == 0), y] for j, y in enumerate(np.linspace(0.0, -0.05, 34)[1:-1])]
    ring = ccw(np.array([[-0.1, -0.05], [-0.01, -0.05], [-0.01, 0.0], [-0.1, 0.0], *side]))
    pieces = convex_pieces(ring)
    union = shapely.union_all([shapely.Polygon(p) for p in pieces])
    assert union.symmetric_difference(shapely.Polygon(ring)).area < 1e-12
    assert abs(sum(shapely.Polygon(p).area for p in pieces) - shapely.Polygon(ring).area) < 1e-12  # no overlaps
    assert all(is_convex(p) for p in pieces)
    assert sum(1 for p in pieces if p[:, 0].max() > -0.05) == 1
    assert len(pieces) == 17  # 16 teeth and the body


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 24))
def test_convex_pieces_tile_random_star_polygons(seed, n):
    from apo_contacts.polygons import ccw, convex_pieces, is_convex

    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0, 2 * np.pi, n))
    radius = rng.uniform(0.3, 1.0, n)
    ring = ccw(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    poly = shapely.Polygon(ring)
    if not poly.is_valid or poly.area < 1e-3:
        return
    pieces = convex_pieces(ring)
    assert all(is_convex(p) for p in pieces)
    assert abs(sum(shapely.Polygon(p).area for p in pieces) - poly.area) < 1e-9
    assert shapely.union_all([shapely.Polygon(p) for p in pieces]).symmetric_difference(poly).area < 1e-9
