"""``apo bench perception``: tracker accuracy vs ground truth and throughput with the stage split.

Runs the tracker over each stereo bag (default: the bundled ``bags/*_stereo``), prints
planar pose errors (median / p95, trusted frames only), the share of frames trusted, the
contact-state agreement (contacts detected from the tracked poses vs the true poses'
exact contacts) and frames/s with the per-stage medians (disparity, cloud, icp, global).

``--rigs tuning|heldout`` runs the rig sweep instead (``sweep``: rigs rendered on the fly,
not bundled): per rig the frames trusted outside occlusion, error median / p95 / max,
trusted-but-wrong frames (> 1 mm or > 1 deg), frames/s and the stage split.
"""

from pathlib import Path

import numpy as np

from apo_contacts.scene import scene_from_json
from apo_perception.evaluate import accuracy, stage_medians
from apo_perception.track import planar_truth, track_bag
from apo_perception.tracker import TrackerConfig

BAGS = Path(__file__).resolve().parents[2] / "bags"


def register(parser):
    """Stereo tracker: planar pose error vs ground truth, frames/s and the per-stage split."""
    parser.add_argument("bags", nargs="*", help="stereo bags (default: bags/*_stereo)")
    parser.add_argument("--stereo", choices=("bm", "sgbm"), default=TrackerConfig.stereo_method)
    parser.add_argument("--rigs", choices=("tuning", "heldout"),
                        help="the rig sweep (rendered now): the rigs the gates were tuned on, or the held-out ones")
    parser.add_argument("--only", nargs="*", default=(), help="with --rigs: only these rig names")
    parser.set_defaults(func=run)


def contact_agreement(scene, results, bag):
    """(frames whose contact set from the tracked pose equals that from the true pose, frames).

    Both through the same detector (``detect_contacts`` with the scene's tolerances), so
    the figure measures what the tracker's error does to the contact states.
    """
    try:
        from apo_contacts.detect import detect_contacts
        from apo_contacts.features import FeatureTable
    except ImportError:
        return None
    trusted = [r for r in results if r.trusted]
    if not trusted:
        return 0, 0
    table = FeatureTable(scene)
    est = np.array([r.planar for r in trusted])
    truth = planar_truth(bag, scene.moving.name, [r.t for r in trusted])
    ok = np.all(np.isfinite(truth), axis=1)
    a = detect_contacts(table, est[ok], scene.tolerances)
    b = detect_contacts(table, truth[ok], scene.tolerances)
    return sum(x == y for x, y in zip(a, b, strict=True)), int(ok.sum())


def engine_check(scene, results, bag):
    """The engine (apo_cspace.model) on the tracked poses: (contact accuracy, sequence equal, sequences).

    Truth: the exact contact sets of the bag's true poses at the tracked frames.
    """
    from types import SimpleNamespace

    from apo_contacts.detect import true_contacts
    from apo_contacts.features import FeatureTable
    from apo_cspace.evaluate import score_model
    from apo_cspace.model import build_model

    trusted = [r for r in results if r.trusted]
    truth = planar_truth(bag, scene.moving.name, [r.t for r in trusted])
    est = np.array([r.planar for r in trusted])
    t = np.array([r.t for r in trusted])
    model = build_model(scene, t, est)
    demo = SimpleNamespace(t=t, true_poses=truth, observed=est, true_contacts=true_contacts(FeatureTable(scene), truth))
    return score_model(scene, demo, model)


def _scene_of(bag_path):
    from apo_perception.bagio import StereoBag

    bag = StereoBag(bag_path)
    for _ in bag.frames():
        break
    return scene_from_json(bag.scene_json, source=f"{bag_path}: scene")


def run(args):
    from apo_contacts.cli_bench import machine_line

    if args.rigs:
        return run_sweep(args, machine_line())
    paths = [Path(p) for p in args.bags] or sorted(p for p in BAGS.glob("*_stereo") if p.is_dir())
    print(machine_line())
    if not paths:
        print(f"no stereo bags in {BAGS}")
        return 2
    config = TrackerConfig(stereo_method=args.stereo)
    print(f"stereo {config.stereo_method}; errors over trusted frames; times are medians per frame")
    for path in paths:
        scene = _scene_of(path)
        results, bag = track_bag(path, scene, config)
        s = accuracy(results, bag).summary()
        st = stage_medians(results)
        size = f"{bag.rig.width}x{bag.rig.height}" if bag.rig else "?"
        print(f"{path.name}: {s['frames']} frames {size}, trusted {s['trusted']}")
        if s["trusted"]:
            print(f"  position error median {s['pos_median_mm']:.3f} mm  p95 {s['pos_p95_mm']:.3f} mm")
            print(f"  theta error    median {s['theta_median_deg']:.3f} deg p95 {s['theta_p95_deg']:.3f} deg")
        agree = contact_agreement(scene, results, bag)
        if agree:
            print(f"  contact sets (detected) equal to those of the true poses: {agree[0]}/{agree[1]} frames")
        try:
            sc = engine_check(scene, results, bag)
            print(f"  engine on the tracked poses: contact accuracy {sc.contact_accuracy:.2f}, "
                  f"segment sequence {'equals' if sc.sequence_ok else 'differs from'} the truth "
                  f"({len(sc.model_sequence)} vs {len(sc.true_sequence)} segments)")
        except Exception as e:  # noqa: BLE001 - the engine is another package's; report, do not stop the bench
            print(f"  engine on the tracked poses: failed ({type(e).__name__}: {e})")
        split = "  ".join(f"{k} {v:.1f}" for k, v in st.items() if k != "total")
        tracked = [sum(r.stage_ms.values()) for r in results if r.stage_ms.get("global", 0.0) < 1.0]
        fps = 1000.0 / np.median(tracked) if tracked else float("nan")
        print(f"  {fps:.1f} frames/s while tracking (median {np.median(tracked):.1f} ms); all frames median {st['total']:.1f} ms")
        print(f"  stage ms: {split}")
        cpu = np.median([r.cpu_ms for r in results])
        print(f"  CPU per frame median {cpu:.1f} ms ({1000.0 / cpu:.1f} frames/s of CPU; the wall time includes other load)")
        if bag.damage:
            print(f"  damage: {bag.damage}")
    return 0


def run_sweep(args, machine):
    """``--rigs``: render and track each rig of the chosen set; per-rig lines and a total."""
    from apo_perception import sweep

    cases = [c for c in sweep.SETS[args.rigs] if not args.only or c.name in args.only]
    print(machine)
    print(f"rig sweep {args.rigs}: {len(cases)} rigs, stereo {args.stereo}; errors over trusted frames; "
          f"'wrong' = trusted and > {1e3 * sweep.WRONG_M:g} mm or > {np.degrees(sweep.WRONG_RAD):g} deg off")
    config = TrackerConfig(stereo_method=args.stereo)
    out = []
    for case in cases:
        res, _ = sweep.run_rendered(sweep.render_case(case), config)
        out.append(res)
        print("\n".join(sweep.summary_lines(res)), flush=True)
    big = [c for c in out if c.part_px >= sweep.MIN_PART_PX]
    clear = sum(c.clear for c in big)
    pos = np.concatenate([c.pos_mm for c in out]) if out else np.zeros(0)
    th = np.concatenate([c.theta_deg for c in out]) if out else np.zeros(0)
    print(f"all rigs: trusted but wrong {sum(c.wrong for c in out)}; rigs with the part >= {sweep.MIN_PART_PX:g} px: "
          f"trusted outside occlusion {sum(c.trusted_clear for c in big)}/{clear}")
    if len(pos):
        print(f"  all trusted: position mm median {np.median(pos):.3f} p95 {np.percentile(pos, 95):.3f} "
              f"p99 {np.percentile(pos, 99):.3f} max {pos.max():.3f}; theta deg median {np.median(th):.3f} "
              f"p95 {np.percentile(th, 95):.3f} p99 {np.percentile(th, 99):.3f} max {th.max():.3f}")
    print(f"  slowest rig {min(c.fps for c in out):.1f} frames/s")
    return 0
