"""``apo execute``: validate a model's path and run it on the simulated gantry (offline)."""

import math
import os

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_contacts.outputs import all_or_none, check_output, check_output_dir
from apo_contacts.scene import load_scene
from apo_cspace.io import write_json
from apo_execution.config import ExecConfig, MonitorSettings
from apo_execution.execute import execute
from apo_execution.modelio import load_model
from apo_execution.world import Displacement

N_FRAMES = 6


def register(parser):
    """Run a model's path on the simulated gantry; write the execution result JSON."""
    parser.add_argument("--scene", required=True, help="scene JSON (formats.md)")
    parser.add_argument("--model", required=True, help="model JSON written by apo model")
    parser.add_argument("--output", required=True, help="execution result JSON to write")
    parser.add_argument("--frames", metavar="DIR", help="write a filmstrip PNG of the run into DIR")
    parser.add_argument("--mode", choices=("position", "hybrid"), default="position",
                        help="position control, or hybrid (small force along the contact normals)")
    parser.add_argument("--speed-scale", type=float, default=1.0, help="fraction of the velocity limits (0, 1]")
    parser.add_argument("--max-duration", type=float, default=ExecConfig.max_duration_s, metavar="S",
                        help="refuse a trajectory longer than this many simulated seconds (default %(default)g)")
    parser.add_argument("--allow-partial", action="store_true",
                        help="run a model that covers only part of its demonstration (its coverage says so)")
    parser.add_argument("--displace", type=float, nargs=3, metavar=("DX", "DY", "DTHETA"), default=(0.0, 0.0, 0.0),
                        help="simulate the fixed parts moved by this rigid motion (m, m, rad about the world "
                             "origin); the executor still plans with the scene")
    parser.add_argument("--grasp-rotate", type=float, default=0.0, metavar="DTHETA",
                        help="simulate the part held turned by this much in the gripper (rad)")
    parser.add_argument("--monitor", action="store_true",
                        help="monitor the sensed contact state against the model's; recover or stop on deviations")
    parser.set_defaults(func=run)


def run(args):
    if not (math.isfinite(args.speed_scale) and 0 < args.speed_scale <= 1):
        raise InputError("--speed-scale", None, "must be in (0, 1]")
    if not (math.isfinite(args.max_duration) and args.max_duration > 0):
        raise InputError("--max-duration", None, "must be a positive number of seconds")
    check_output(args.output, "execution result")
    if args.frames:
        check_output_dir(args.frames, "frames folder")
    scene = load_scene(args.scene)
    table = FeatureTable(scene)
    path = load_model(args.model, table, scene.name)
    if not all(math.isfinite(v) for v in (*args.displace, args.grasp_rotate)):
        raise InputError("--displace/--grasp-rotate", None, "must be finite numbers")
    world = Displacement(*args.displace, grasp_rad=args.grasp_rotate)
    cfg = ExecConfig(mode=args.mode, speed_scale=args.speed_scale, max_duration_s=args.max_duration,
                     allow_partial=args.allow_partial, monitor=MonitorSettings(enabled=bool(args.monitor)))
    result, frames = execute(scene, path, cfg, frame_times=N_FRAMES if args.frames else 0, world=world)
    if result["refused"]:  # the robot did not move; nothing is written
        where, _, why = result["reason"].partition(": ")
        raise InputError(args.model, where, "refused: " + why)
    with all_or_none():
        if args.frames and frames:
            from apo_execution.render import write_filmstrip

            png = os.path.join(args.frames, "filmstrip.png")
            write_filmstrip(frames, png, f"{scene.name}: {'success' if result['success'] else 'failure'}",
                            events=result.get("monitor"))
            result["frames"] = png
        write_json(args.output, result)
    if path.partial:
        c = path.coverage
        print(f"note: partial model ({c['observations']} of {c['expected']} observations), run as asked")
    status = "success" if result["success"] else ("jammed" if result["jammed"] else
                                                  "stopped" if result["stopped"] else "failed")
    e = result["final_error"]
    print(f"{status}: final error {1e3 * e['position_m']:.3f} mm, {e['theta_rad']:.4f} rad; "
          f"peak contact force {result['peak_contact_force_n']:.2f} N; {result['duration_s']:.2f} s"
          + (f"; {len(result['monitor'])} monitor events" if "monitor" in result else "") + f" -> {args.output}")
    return 0 if result["success"] else 1
