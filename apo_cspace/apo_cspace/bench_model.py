"""``apo bench model``: accuracy and cost of the modeling engine on generated demonstrations."""

import math
import statistics
import time

import numpy as np

from apo_contacts.cli_bench import machine_line


def register(parser):
    """Modeling engine: contact accuracy, error reduction, penetration and ms per observation."""
    parser.add_argument("--frames", type=int, nargs="+", default=[64, 400])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per case (median reported)")
    parser.add_argument("--seeds", type=int, default=10, help="noise draws per case (accuracy averaged; sequence right counted)")
    parser.add_argument("--scenes", nargs="+", default=None, help="builtin scene names (default: all)")
    parser.add_argument("--sigma-xy", type=float, default=0.0005)
    parser.add_argument("--sigma-theta-deg", type=float, default=0.3)
    parser.add_argument("--extra-vertices", type=int, nargs="*", default=[0, 16, 32, 64],
                        help="cost scaling: peg-in-hole with this many more fixed vertices, away from contact")
    parser.set_defaults(func=run)


def run(args):
    from apo_cspace.evaluate import score_model
    from apo_cspace.model import ModelParams, build_model
    from apo_cspace.synth import builtin_names, generate, load_builtin

    print(machine_line())
    print(f"noise: sigma_xy {args.sigma_xy * 1e3:.2f} mm, sigma_theta {args.sigma_theta_deg:.2f} deg; "
          f"median of {args.repeats} timed runs; accuracy over {args.seeds} seeds")
    print("ms/obs: cold run (the scene's c-space features built anew); warm: features kept from a previous log")
    head = (f"{'scene':<19}{'verts':>6}{'frames':>7}{'segs':>5}{'seq ok':>8}{'contact %':>10}"
            f"{'rms raw':>9}{'rms corr':>9}{'ratio':>7}{'pen (m)':>10}{'ms/obs':>8}{'warm':>8}{'ms total':>9}")
    print(head)
    worst = {"accuracy": 1.0, "ratio": 0.0, "pen": 0.0}
    for name in args.scenes or builtin_names():
        scene, motion = load_builtin(name)
        verts = len(scene.moving.polygon) + sum(len(b.polygon) for b in scene.fixed)
        for frames in args.frames:
            accs, oks, raws, cors, pens, segs = [], [], [], [], [], []
            demo0 = None
            for seed in range(args.seeds):
                demo = generate(scene, motion, np.random.default_rng(seed), sigma_xy=args.sigma_xy,
                                sigma_theta=math.radians(args.sigma_theta_deg), frames=frames)
                demo0 = demo0 or demo
                model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
                s = score_model(scene, demo, model)
                accs.append(s.contact_accuracy)
                oks.append(s.sequence_ok)
                raws.append(s.rms_raw_mm)
                cors.append(s.rms_corrected_mm)
                pens.append(s.max_penetration_m)
                segs.append(len(model.segments))
            med, med_warm = _timed(scene, demo0, args.repeats)
            ratio = statistics.mean(cors) / statistics.mean(raws)
            worst["accuracy"] = min(worst["accuracy"], min(accs))
            worst["ratio"] = max(worst["ratio"], ratio)
            worst["pen"] = max(worst["pen"], max(pens))
            print(f"{name:<19}{verts:>6}{frames:>7}{statistics.median(segs):>5.0f}{sum(oks):>5}/{len(oks):<2}"
                  f"{100 * statistics.mean(accs):>10.2f}{statistics.mean(raws):>9.3f}{statistics.mean(cors):>9.3f}"
                  f"{ratio:>7.2f}{max(pens):>10.1e}{1e3 * med / frames:>8.3f}{1e3 * med_warm / frames:>8.3f}{1e3 * med:>9.1f}")
    print(f"worst: contact accuracy {100 * worst['accuracy']:.2f}% (target >= 98), "
          f"corrected/raw RMS {worst['ratio']:.2f} (target <= 0.5), penetration {worst['pen']:.1e} m (target <= 1e-6)")
    if args.extra_vertices:
        _vertex_scaling(args)
    return 0


def _vertex_scaling(args):
    """ms/obs of peg-in-hole with more fixed vertices (teeth on far sides: no new contacts)."""
    from apo_cspace.evaluate import score_model
    from apo_cspace.model import ModelParams, build_model
    from apo_cspace.synth import generate, peg_in_hole_with_extra_vertices

    print("cost vs polygon vertices (peg-in-hole, extra fixed vertices on its far sides):")
    print(f"{'verts':>6}{'frames':>7}{'seq ok':>8}{'ms/obs':>8}{'warm':>8}")
    for extra in args.extra_vertices:
        scene, motion = peg_in_hole_with_extra_vertices(extra)
        verts = len(scene.moving.polygon) + sum(len(b.polygon) for b in scene.fixed)
        for frames in args.frames:
            demo = generate(scene, motion, np.random.default_rng(0), sigma_xy=args.sigma_xy,
                            sigma_theta=math.radians(args.sigma_theta_deg), frames=frames)
            ok = score_model(scene, demo, build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))).sequence_ok
            cold, warm = _timed(scene, demo, args.repeats)
            print(f"{verts:>6}{frames:>7}{'yes' if ok else 'NO':>8}{1e3 * cold / frames:>8.3f}{1e3 * warm / frames:>8.3f}")


def _timed(scene, demo, repeats):
    """Median seconds of a cold build (the scene's features anew) and of a warm one (kept)."""
    from apo_cspace import model as model_module
    from apo_cspace.model import ModelParams, build_model

    cold, warm = [], []
    for _ in range(repeats):
        model_module._SCENES.clear()
        t0 = time.perf_counter()
        build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene))
        warm.append(time.perf_counter() - t0)
    return statistics.median(cold), statistics.median(warm)
