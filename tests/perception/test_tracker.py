"""Tracker accuracy on a short bag, lost-track recovery, and the planar refinement."""

import numpy as np

from apo_perception.evaluate import accuracy
from apo_perception.planar import refine_planar
from apo_perception.track import track_bag


def test_tracks_short_bag_against_ground_truth(short_bag):
    path, scene, _ = short_bag
    results, bag = track_bag(path, scene)
    acc = accuracy(results, bag)
    assert acc.trusted >= 7, [r.quality[r.moving] for r in results]
    # ten frames only: looser than the issue targets (measured on the bundled bags by apo bench perception)
    assert np.median(acc.pos_err) < 0.0012
    assert np.degrees(np.median(acc.theta_err)) < 1.0
    assert np.percentile(acc.pos_err, 95) < 0.0025
    for r in results:
        assert set(r.T_cam_part) >= {scene.moving.name, *(b.name for b in scene.fixed)} or not r.trusted
        q = r.quality[r.moving]
        assert (q.fitness > 0.9 and q.points >= 200) if r.trusted else q.source in ("none", "underdetermined")


def test_recovers_after_a_jump(jump_bag):
    path, scene, poses = jump_bag
    results, bag = track_bag(path, scene)
    assert sum(r.trusted for r in results[:5]) >= 3
    after = results[5:]
    assert any(r.quality[r.moving].source == "global" for r in after[:2])
    assert sum(r.trusted for r in after) >= 3  # the re-acquired and the settling frame are left out
    assert all(not r.trusted for r in results if r.quality[r.moving].source in ("global", "settling"))
    for r, q in zip(results, poses, strict=True):
        if r.trusted:  # a trusted pose is never a wrong one
            assert np.hypot(*(r.planar[:2] - q[:2])) < 0.003
            assert abs(r.planar[2] - q[2]) < np.radians(2)


def test_planar_refinement_recovers_pose_from_wall_points():
    rng = np.random.default_rng(0)
    poly = np.array([[-0.01, 0.0], [0.01, 0.0], [0.01, 0.06], [-0.01, 0.06]])
    true = np.array([0.003, -0.002, 0.2])
    c, s = np.cos(true[2]), np.sin(true[2])
    R = np.array([[c, -s], [s, c]])
    pts = []
    for i in (1, 2):  # two visible walls
        a, b = poly[i], poly[(i + 1) % 4]
        u = rng.uniform(0, 1, 400)
        xy = (a + u[:, None] * (b - a)) @ R.T + true[:2]
        pts.append(np.column_stack([xy, rng.uniform(0.002, 0.025, 400)]))
    pts = np.concatenate(pts)
    pts[:, :2] += rng.normal(0, 2e-4, (len(pts), 2))
    q, used, rmse, determined, pos_std, theta_std = refine_planar(poly, 0.03, pts, true + [0.001, -0.001, 0.02])
    assert determined and used > 700 and rmse < 4e-4
    assert 0 < pos_std < 1e-4 and 0 < theta_std < np.radians(0.2)  # 800 points of 0.2 mm noise
    assert np.hypot(*(q[:2] - true[:2])) < 5e-5 and abs(q[2] - true[2]) < 1e-3
    # a single wall leaves the pose undetermined along it (the aperture problem): flagged
    assert not refine_planar(poly, 0.03, pts[:400], true).determined
    assert refine_planar(poly, 0.03, pts[:40], true) is None  # too few wall points
    # seen from a camera almost edge-on to the first wall, only the second one counts
    assert not refine_planar(poly, 0.03, pts, true, eye=_eye(true, R, 85.0)).determined
    assert refine_planar(poly, 0.03, pts, true, eye=_eye(true, R, 45.0)).determined


def test_corner_pivot_bag_meets_the_accuracy_target():
    """The bundled corner-pivot bag: a thin plate pivoting under the hand, where the walls
    seen in some frames leave its long axis free; those frames must be left out, not trusted."""
    from pathlib import Path

    from apo_perception.bench import _scene_of

    path = Path(__file__).resolve().parents[2] / "bags" / "corner_pivot_stereo"
    results, bag = track_bag(path, _scene_of(path))
    acc = accuracy(results, bag)
    # frames whose walls leave theta within ~0.2 deg only (planar std) are left out: 0.6-0.9 deg off
    assert acc.trusted >= 12
    assert acc.pos_err.max() <= 0.001 and np.degrees(acc.theta_err.max()) <= 1.0  # none trusted but wrong
    assert any(r.quality[r.moving].source == "underdetermined" and not r.trusted for r in results)
    assert np.median(acc.pos_err) <= 0.0003 and np.degrees(np.median(acc.theta_err)) <= 0.2
    assert np.percentile(acc.pos_err, 95) <= 0.001 and np.degrees(np.percentile(acc.theta_err, 95)) <= 0.5


def _eye(pose, R, deg):
    """A camera 0.3 m from the refinement test's part, ``deg`` from its first wall's normal."""
    a = pose[2] + np.radians(deg)
    return np.array([*(pose[:2] + np.array([0.0, 0.03]) @ R.T + 0.3 * np.array([np.cos(a), np.sin(a)])), 0.015])


def test_camera_refinement_converges_from_a_poor_prior():
    """From an extrinsic prior 5 mm / 1 deg off, the fixture evidence so far brings the camera
    estimate (reported per frame) to where it maps the working area within 0.5 mm (a sideways
    shift traded for a small turn barely moves the scene, so the pose itself is not the test)."""
    import math

    from apo_perception import sweep

    case = sweep.RigCase("prior-5mm", "peg-in-hole", 0.30, 0.05, 640, 42, 50, 2.0, frames=6, hand_frames=0,
                         prior_error=(0.005, math.radians(1.0)), seed=5)
    rendered = sweep.render_case(case)
    summary, results = sweep.run_rendered(rendered)
    corners = np.concatenate([np.column_stack([b.polygon, np.full(len(b.polygon), rendered.scene.thickness)])
                              for b in rendered.scene.fixed])

    def off(T):  # where the estimate puts the fixture's top corners, seen by the true camera [mm]
        cam = (corners - rendered.rig.T_world_left[:3, 3]) @ rendered.rig.T_world_left[:3, :3]
        return 1e3 * np.abs(cam @ T[:3, :3].T + T[:3, 3] - corners).max()

    first, per_frame = off(rendered.prior.T_world_left), [off(r.T_world_cam) for r in results]
    assert first > 4.0 and per_frame[-1] < 0.5, (first, per_frame)
    assert len(per_frame) == summary.frames
