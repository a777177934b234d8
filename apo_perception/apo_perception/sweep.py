"""Rig sweep: the tracker on stereo rigs it was not tuned for, rendered on the fly.

A ``RigCase`` is one rig (distance, baseline, focal length, elevation, azimuth), one
bundled scene and motion, the moving part's height (``height_ratio`` x the fixture
thickness; 1.0 = a top face flush with the fixture) and a ``RenderStyle`` (texture, light,
noise, occluder). ``TUNING`` is what the quality gates were calibrated on; ``HELDOUT``
is never tuned on and only measured. Frames are rendered in memory (nothing bundled)
and tracked by the same ``Tracker`` as ``apo track``, from a disturbed extrinsic prior and
initial pose as the recorder writes them.
"""

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from apo_perception.camera import rig_for_scene
from apo_perception.record import INITIAL_ERROR, PRIOR_ERROR, hand_pose, perturb
from apo_perception.render import RenderStyle, StereoRenderer

WRONG_M, WRONG_RAD = 0.001, math.radians(1.0)  # a trusted frame beyond either is "trusted but wrong"
MIN_PART_PX = 25.0  # the targets hold where the moving part is at least this many pixels across


@dataclass(frozen=True)
class RigCase:
    """One rig of the sweep (see the module docstring)."""

    name: str
    scene: str
    distance_m: float
    baseline_m: float
    focal_px: float
    elevation_deg: float
    azimuth_deg: float
    height_ratio: float = 2.0
    style: RenderStyle = field(default_factory=RenderStyle)
    frames: int = 20
    hand_every: int = 8  # frames k with k % hand_every >= hand_every - hand_frames carry the hand
    hand_frames: int = 2
    seed: int = 0
    size: tuple = (640, 480)
    prior_error: tuple = PRIOR_ERROR


def _style(**kw):
    return RenderStyle(**kw)


CAPSULE = dict(hand_shape="capsule", hand_size_m=(0.016, 0.05, 0.016))
TUNING = [
    RigCase("t-peg-far-879", "peg-in-hole", 0.60, 0.06, 879.2, 55, 30, 2.0, _style(noise_sigma=2.0, **CAPSULE)),
    RigCase("t-slot-flush", "chamfered-slot", 0.35, 0.05, 640, 35, 120, 1.0, _style(noise_sigma=1.0)),
    RigCase("t-pivot-near", "corner-pivot", 0.25, 0.04, 500, 65, -40, 1.5, _style(noise_sigma=1.5, texture_feature_m=0.0008)),
    RigCase("t-peg-1m", "peg-in-hole", 1.00, 0.15, 1400, 45, 200, 2.0,
            _style(texture_feature_m=0.002, hand_size_m=(0.04, 0.03, 0.03))),
    RigCase("t-slot-low", "chamfered-slot", 0.50, 0.10, 1000, 25, 60, 3.0,
            _style(noise_sigma=2.5, texture_contrast=0.6, light_direction=(-0.5, 0.2, 1.0))),
    RigCase("t-peg-flush-top", "peg-in-hole", 0.40, 0.08, 800, 70, -100, 1.0, _style(noise_sigma=1.0)),
]
HELDOUT = [
    RigCase("h-slot-far-879", "chamfered-slot", 0.60, 0.06, 879.2, 55, 30, 2.0, _style(noise_sigma=2.0, **CAPSULE), seed=11),
    RigCase("h-pivot-mid", "corner-pivot", 0.45, 0.07, 900, 40, 150, 2.0, _style(noise_sigma=1.0), seed=12),
    RigCase("h-peg-low", "peg-in-hole", 0.30, 0.05, 640, 30, -60, 1.5,
            _style(texture_feature_m=0.0016, light_direction=(0.6, -0.3, 1.0)), seed=13),
    RigCase("h-slot-flush-far", "chamfered-slot", 0.80, 0.12, 1200, 60, 250, 1.0, _style(noise_sigma=1.5), seed=14),
    RigCase("h-peg-noisy", "peg-in-hole", 0.70, 0.09, 1100, 50, 80, 2.5, _style(noise_sigma=3.0, **CAPSULE), seed=15),
    RigCase("h-pivot-far", "corner-pivot", 0.90, 0.15, 1300, 35, 10, 1.5, _style(noise_sigma=1.0), seed=16),
]
SETS = {"tuning": TUNING, "heldout": HELDOUT}


@dataclass
class Rendered:
    """A rendered sequence: scene (with ``initial_pose`` / ``moving_height``), rigs, frames, truth."""

    case: RigCase
    scene: object
    rig: object  # true extrinsic
    prior: object  # the rig with the disturbed extrinsic the tracker starts from
    t: np.ndarray
    poses: np.ndarray
    occluded: np.ndarray  # (N,) bool: the hand is in the frame
    images: list  # [(left, right)]


def part_px(case, scene):
    """The moving part's smaller extent in pixels at the rig's working distance."""
    return float(np.ptp(scene.moving.polygon, axis=0).min()) * case.focal_px / case.distance_m


def render_case(case):
    """Render a ``RigCase`` (see ``Rendered``)."""
    from apo_contacts.scene import scene_from_json
    from apo_cspace.synth import generate, load_builtin

    base, motion = load_builtin(case.scene)
    data = dict(base.to_json(), moving_height=case.height_ratio * base.thickness)
    scene = scene_from_json(data, source=case.name)
    demo = generate(scene, motion, np.random.default_rng(case.seed), frames=case.frames)
    t, poses = np.asarray(demo.t, float), np.asarray(demo.true_poses, float)
    rig = rig_for_scene(scene, poses, size=case.size, baseline=case.baseline_m, elevation_deg=case.elevation_deg,
                        azimuth_deg=case.azimuth_deg, distance=case.distance_m, fx=case.focal_px)
    rng = np.random.default_rng(case.seed + 1000)
    prior = replace(rig, T_world_left=perturb(rig.T_world_left, rng, *case.prior_error))
    initial = poses[0] + rng.uniform(-1, 1, 3) * [INITIAL_ERROR[0], INITIAL_ERROR[0], INITIAL_ERROR[1]]
    scene = scene_from_json(dict(data, initial_pose=[float(v) for v in initial]), source=case.name)
    occluded = np.array([k % case.hand_every >= case.hand_every - case.hand_frames for k in range(len(t))])
    renderer = StereoRenderer(scene, rig, seed=case.seed, hand=True, style=case.style)
    try:
        images = [renderer.render(q, hand_pose(scene, q, case.style.hand_gap_m) if occ else None)
                  for q, occ in zip(poses, occluded, strict=True)]
    finally:
        renderer.close()
    return Rendered(case, scene, rig, prior, t, poses, occluded, images)


@dataclass
class CaseResult:
    """Per-rig figures (errors over trusted frames, mm / deg)."""

    name: str
    part_px: float
    frames: int
    clear: int  # frames without the hand
    trusted_clear: int
    trusted: int
    wrong: int  # trusted but > WRONG_M or > WRONG_RAD off
    pos_mm: np.ndarray
    theta_deg: np.ndarray
    fps: float  # frames over the wall time of all (includes other load on the machine)
    cpu_fps: float  # frames over the process CPU time of all
    stage_ms: dict  # mean per frame
    camera_mm: float  # final extrinsic position error
    camera_deg: float
    failure: str = None  # the tracker's own diagnosis (``diagnose``)


def run_rendered(r, config=None):
    """Track a ``Rendered`` sequence; returns (``CaseResult``, list of FrameResult)."""
    from apo_perception.tracker import Tracker, TrackerConfig

    tracker = Tracker(r.scene, r.prior, config or TrackerConfig(), initial_pose=r.scene.extra["initial_pose"])
    results, wall = [], []
    for ti, (left, right) in zip(r.t, r.images, strict=True):
        t0 = time.perf_counter()
        results.append(tracker.step(ti, left, right))
        wall.append(time.perf_counter() - t0)
    pos, th, wrong = [], [], 0
    for res, q in zip(results, r.poses, strict=True):
        if res.trusted:
            e = np.hypot(*(res.planar[:2] - q[:2]))
            a = abs((res.planar[2] - q[2] + math.pi) % (2 * math.pi) - math.pi)
            pos.append(1e3 * e)
            th.append(math.degrees(a))
            wrong += e > WRONG_M or a > WRONG_RAD
    trusted = np.array([res.trusted for res in results])
    keys = sorted({k for res in results for k in res.stage_ms})
    stages = {k: float(np.mean([res.stage_ms.get(k, 0.0) for res in results])) for k in keys}
    D = np.linalg.inv(r.rig.T_world_left) @ tracker.T_world_cam
    cam_deg = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(D[:3, :3]) - 1) / 2))))
    from apo_perception.diagnosis import diagnose

    out = CaseResult(r.case.name, part_px(r.case, r.scene), len(results), int((~r.occluded).sum()),
                     int((trusted & ~r.occluded).sum()), int(trusted.sum()), int(wrong), np.array(pos), np.array(th),
                     len(wall) / float(np.sum(wall)), 1e3 * len(results) / float(np.sum([res.cpu_ms for res in results])), stages, 1e3 * float(np.linalg.norm(D[:3, 3])), cam_deg,
                     diagnose(results))
    return out, results


def summary_lines(c):
    """Printable lines for one ``CaseResult``."""
    share = c.trusted_clear / c.clear if c.clear else float("nan")
    lines = [f"{c.name}: part {c.part_px:.0f} px, trusted {c.trusted}/{c.frames}, outside occlusion "
             f"{c.trusted_clear}/{c.clear} ({100 * share:.0f} %), trusted but wrong {c.wrong}"]
    if len(c.pos_mm):
        lines.append(f"  position mm median {np.median(c.pos_mm):.3f} p95 {np.percentile(c.pos_mm, 95):.3f} "
                     f"max {c.pos_mm.max():.3f}; theta deg median {np.median(c.theta_deg):.3f} "
                     f"p95 {np.percentile(c.theta_deg, 95):.3f} max {c.theta_deg.max():.3f}")
    split = "  ".join(f"{k} {v:.1f}" for k, v in c.stage_ms.items())
    lines.append(f"  {c.fps:.1f} frames/s ({c.cpu_fps:.1f} of CPU); mean stage ms: {split}; "
                 f"final camera {c.camera_mm:.2f} mm / {c.camera_deg:.2f} deg off")
    if c.failure:
        lines.append(f"  tracker diagnosis: {c.failure}")
    return lines
