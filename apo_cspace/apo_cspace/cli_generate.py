"""`apo generate`: write a synthetic demonstration (scene, observations, ground truth)."""

import json
import math
import os

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_contacts.scene import load_scene
from apo_cspace.io import write_text
from apo_cspace.synth import builtin_motion_path, builtin_names, builtin_scene_path, generate, load_motion
from apo_cspace.synth.demo import SIGMA_THETA, SIGMA_XY
from apo_cspace.synth.io import (
    builtin_scene_names,
    motion_scene_name,
    save_observations_csv,
    save_truth_json,
)
from apo_cspace.synth.physical import SIGMA_LEVELS, simulated_demo
from apo_cspace.synth.scenarios import SCENES as SIM_SCENES


def register(parser):
    """Generate a synthetic demonstration: DIR/scene.json, observations.csv, truth.json."""
    names = ", ".join(builtin_names())
    parser.add_argument(
        "--scene",
        default=None,
        help=f"scene JSON path or builtin name ({', '.join(builtin_scene_names())}); default: the motion's scene",
    )
    parser.add_argument("--motion", default=None, help=f"motion JSON path or builtin demonstration name ({names})")
    parser.add_argument(
        "--physics",
        default=None,
        metavar="SCENE",
        help="instead of a scripted motion: a physically simulated demonstration in a simulated scene "
        f"({', '.join(SIM_SCENES)}), its motion drawn from --seed (tuning seeds < 1000, held-out >= 1000)",
    )
    parser.add_argument(
        "--sigma-mm", type=float, default=None,
        help=f"--physics noise level in mm ({', '.join(map(str, SIGMA_LEVELS))}; theta noise follows; default 0.5)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed of the noise (default 0)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--frames", type=int, default=None, help="number of frames (default: the motion's, 64)")
    group.add_argument("--rate", type=float, default=None, help="frame rate in Hz instead of --frames")
    parser.add_argument("--sigma-xy", type=float, default=SIGMA_XY, help=f"position noise, m (default {SIGMA_XY})")
    parser.add_argument(
        "--sigma-theta", type=float, default=SIGMA_THETA, help=f"angle noise, rad (default {SIGMA_THETA:.6f})"
    )
    parser.add_argument("--outliers", type=float, default=0.0, help="fraction of outlier frames (default 0)")
    parser.add_argument("--out", required=True, help="output folder (created if missing)")
    parser.set_defaults(func=run)


def _resolve(value, builtin_path, names, kind):
    if os.path.exists(value):
        return value
    if value in names:
        return builtin_path(value)
    raise InputError(value, None, f"no such {kind} file or builtin name (builtins: {', '.join(names)})")


def run(args):
    for name, v, ok in (
        ("--frames", args.frames, lambda x: x >= 2),
        ("--rate", args.rate, lambda x: x > 0),
        ("--sigma-xy", args.sigma_xy, lambda x: x >= 0),
        ("--sigma-theta", args.sigma_theta, lambda x: x >= 0),
        ("--outliers", args.outliers, lambda x: 0 <= x <= 1),
    ):
        if v is not None and not (math.isfinite(v) and ok(v)):
            raise InputError(name, None, f"invalid value {v}")
    if args.physics is not None:
        demo = _simulated(args)
    else:
        demo = _scripted(args)
    os.makedirs(args.out, exist_ok=True)
    write_text(os.path.join(args.out, "scene.json"), json.dumps(demo.scene.to_json(), indent=1) + "\n")
    save_observations_csv(demo, os.path.join(args.out, "observations.csv"))
    save_truth_json(demo, os.path.join(args.out, "truth.json"))
    print(f"{len(demo.t)} frames, {len(demo.true_segments)} segments, {demo.t[-1]:.2f} s -> {args.out}")
    return 0


def _simulated(args):
    if args.motion is not None or args.scene is not None or args.rate is not None:
        raise InputError("--physics", None, "takes no --motion, --scene or --rate (the scene and motion come from --seed)")
    if args.physics not in SIM_SCENES:
        raise InputError("--physics", None, f"unknown simulated scene {args.physics!r} (have: {', '.join(SIM_SCENES)})")
    sigma = 0.5 if args.sigma_mm is None else args.sigma_mm
    if sigma not in SIGMA_LEVELS:
        raise InputError("--sigma-mm", None, f"must be one of {', '.join(map(str, SIGMA_LEVELS))}")
    if args.seed < 0:
        raise InputError("--seed", None, "must be >= 0")
    return simulated_demo(args.physics, args.seed, args.frames or 64, sigma)


def _scripted(args):
    if args.motion is None:
        raise InputError("--motion", None, "give --motion (a scripted demonstration) or --physics SCENE")
    if args.sigma_mm is not None:
        raise InputError("--sigma-mm", None, "is for --physics (scripted motions take --sigma-xy/--sigma-theta)")
    motion_path = _resolve(args.motion, builtin_motion_path, builtin_names(), "motion")
    scene_arg = args.scene or motion_scene_name(motion_path)
    if not scene_arg:
        raise InputError(motion_path, "scene", "the motion names no scene: give --scene")
    scene = load_scene(_resolve(scene_arg, builtin_scene_path, builtin_scene_names(), "scene"))
    motion = load_motion(motion_path, FeatureTable(scene))
    return generate(
        scene,
        motion,
        args.seed,
        sigma_xy=args.sigma_xy,
        sigma_theta=args.sigma_theta,
        rate=args.rate,
        frames=args.frames,
        outliers=args.outliers,
    )
