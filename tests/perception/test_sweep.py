"""The rig sweep: rig lists that span the issue's ranges, and a rendered case as the tracker sees it."""

import numpy as np

from apo_perception import sweep
from apo_perception.render import RenderStyle


def test_tuning_and_heldout_rigs_are_separate_and_span_the_ranges():
    tuning, held = {c.name for c in sweep.TUNING}, {c.name for c in sweep.HELDOUT}
    assert not tuning & held and len(tuning) == len(sweep.TUNING) and len(held) == len(sweep.HELDOUT)
    for cases in (sweep.TUNING, sweep.HELDOUT):
        assert any(c.height_ratio == 1.0 for c in cases)  # a flush top in both
        assert {c.style.hand_shape for c in cases} == {"box", "capsule"}
    every = sweep.TUNING + sweep.HELDOUT
    assert min(c.distance_m for c in every) <= 0.25 and max(c.distance_m for c in every) >= 1.0
    assert min(c.baseline_m for c in every) <= 0.04 and max(c.baseline_m for c in every) >= 0.15
    assert min(c.focal_px for c in every) <= 500 and max(c.focal_px for c in every) >= 1400
    assert min(c.elevation_deg for c in every) <= 25 and max(c.elevation_deg for c in every) >= 70


def test_a_rendered_case_has_the_rig_truth_and_hand_schedule():
    case = sweep.RigCase("tiny", "peg-in-hole", 0.5, 0.08, 300, 50, 20, 1.0,
                         RenderStyle(noise_sigma=2.0, hand_shape="capsule", hand_size_m=(0.016, 0.05, 0.016)),
                         frames=4, hand_every=2, hand_frames=1, size=(160, 120))
    r = sweep.render_case(case)
    assert len(r.images) == 4 and r.images[0][0].shape == (120, 160)
    assert list(r.occluded) == [False, True, False, True]
    assert r.scene.extra["moving_height"] == r.scene.thickness  # flush top
    assert r.rig.fx == 300 and abs(r.rig.baseline - 0.08) < 1e-12
    off = np.linalg.norm(r.prior.T_world_left[:3, 3] - r.rig.T_world_left[:3, 3])
    assert abs(off - sweep.PRIOR_ERROR[0]) < 1e-9  # the prior is disturbed, never the truth
    assert not np.array_equal(r.images[1][0], r.images[0][0])
    assert abs(sweep.part_px(case, r.scene) - 0.02 * 300 / 0.5) < 1e-9
