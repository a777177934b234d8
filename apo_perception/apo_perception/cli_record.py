"""``apo demo-record``: render a generated demonstration as a stereo bag."""

import math

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.scene import load_scene
from apo_perception.camera import DEFAULT_SIZE, rig_for_scene
from apo_perception.record import record


def register(parser):
    """Render a demonstration (scene + motion) by a stereo pair into a rosbag2 MCAP bag."""
    parser.add_argument("--scene", required=True, help="bundled scene name (apo_cspace) or a scene JSON file")
    parser.add_argument("--motion", help="bundled motion name (default: the scene's name)")
    parser.add_argument("--out", required=True, help="bag folder to create (must not exist)")
    parser.add_argument("--frames", type=int, default=64, help="number of frames (default 64)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (textures, noise, priors, demo)")
    parser.add_argument("--size", default=f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}", help="image size WxH (default 640x480)")
    parser.add_argument("--no-hand", action="store_true", help="no occluding hand")
    parser.add_argument("--jump", type=float, default=0.0,
                        help="teleport the part by this many metres from the middle frame on (a lost-track test)")
    parser.set_defaults(func=run)


def demo_poses(scene_arg, motion_arg, frames, seed):
    """(scene, t, true poses) of a generated demonstration."""
    from apo_cspace.synth import generate, load_builtin

    name = motion_arg or scene_arg
    try:
        scene, motion = load_builtin(name)
    except KeyError as e:
        raise InputError(name, None, str(e).strip("'\"")) from None
    if scene_arg.endswith(".json"):
        scene = load_scene(scene_arg)
    demo = generate(scene, motion, np.random.default_rng(seed), frames=frames)
    return scene, np.asarray(demo.t, float), np.asarray(demo.true_poses, float)


def run(args):
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise InputError("--size", None, f"{args.size!r} is not WxH") from None
    scene, t, poses = demo_poses(args.scene, args.motion, args.frames, args.seed)
    if args.jump:
        poses = poses.copy()
        mid = len(poses) // 2
        poses[mid:, 0] += args.jump * math.cos(0.5)
        poses[mid:, 1] += args.jump * math.sin(0.5)
    rig = rig_for_scene(scene, poses, size=(w, h))
    desc = f"apo demo-record --scene {args.scene} --motion {args.motion or args.scene} --frames {args.frames} --seed {args.seed}"
    path = record(scene, t, poses, args.out, rig, seed=args.seed, hand=not args.no_hand, description=desc,
                  progress=lambda k, n: print(f"\rframe {k}/{n}", end="", flush=True))
    print(f"\nwrote {path} ({len(t)} frames, {w}x{h})")
    return 0
