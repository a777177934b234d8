"""``apo track``: a stereo bag -> the moving part's observation CSV (formats.md) + quality.

Exit 2 with one line ``apo track: error: BAG: tracking: PROBLEM`` when the tracker trusts
too few frames to model (``diagnosis``); the CSV of what it did track is written first.
"""

import sys

import cv2
import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.inputs.files import read_json
from apo_contacts.outputs import check_output
from apo_contacts.scene import scene_from_json
from apo_cspace.io import write_text
from apo_perception.diagnosis import diagnose
from apo_perception.track import track_bag
from apo_perception.tracker import TrackerConfig

HEADER = "t,x,y,theta,fitness,rmse_m,points,source,pos_std_m,theta_std_rad,cam_x,cam_y,cam_z,cam_rx,cam_ry,cam_rz"


def register(parser):
    """Track the parts of a stereo bag (disparity, ICP) and write the observation CSV."""
    parser.add_argument("--bag", required=True, help="stereo bag folder (or .mcap file)")
    parser.add_argument("--scene", help="scene JSON file (default: the bag's scene topic; "
                        "given both, this file's geometry wins and the bag adds initial_pose / moving_height)")
    parser.add_argument("--output", "-o", required=True, help="observation CSV to write")
    parser.add_argument("--stereo", choices=("bm", "sgbm"), default=TrackerConfig.stereo_method,
                        help="disparity method (default %(default)s)")
    parser.add_argument("--quiet", "-q", action="store_true", help="no per-frame lines")
    parser.add_argument("--allow-damaged", action="store_true",
                        help="on a damaged bag, write the frames before the damage (exit 0, a warning) "
                             "instead of refusing with nothing written")
    parser.set_defaults(func=run)


def csv_text(results):
    """CSV text: header + one row per trusted frame (untrusted frames are left out).

    Quality columns: the fit's fitness, RMSE, points and source, the planar fit's standard
    deviations, and the camera (extrinsic) estimate in use at that frame, position [m] and
    rotation vector [rad] of ``T_world_left``.
    """
    lines = [HEADER]
    for r in results:
        if r.trusted:
            q = r.quality[r.moving]
            cam = r.T_world_cam if r.T_world_cam is not None else np.full((4, 4), np.nan)
            rv = cv2.Rodrigues(cam[:3, :3])[0].ravel() if np.all(np.isfinite(cam)) else np.full(3, np.nan)
            extra = ",".join(f"{v:.6g}" for v in (q.pos_std, q.theta_std, *cam[:3, 3], *rv))
            lines.append(f"{r.t:.9f},{r.planar[0]:.9f},{r.planar[1]:.9f},{r.planar[2]:.9f},{q.fitness:.4f},{q.rmse:.6g},"
                         f"{q.points},{q.source},{extra}")
    return "\n".join(lines) + "\n"


def run(args):
    import warnings

    warnings.simplefilter("always")
    warnings.showwarning = lambda msg, *a, **k: print(f"apo track: warning: {msg}", file=sys.stderr)
    check_output(args.output, "observation CSV")  # before a minute of tracking, not after
    scene = None
    if args.scene:
        scene = read_json(args.scene, "scene file")
        if not isinstance(scene, dict):
            raise InputError(args.scene, None, "scene must be a JSON object")
        scene_from_json(scene, source=args.scene)  # validated here, so errors name the file
    config = TrackerConfig(stereo_method=args.stereo)

    def show(r):
        if not args.quiet:
            q = r.quality[r.moving]
            pose = "untrusted (left out)" if not r.trusted else f"x={r.planar[0]:.5f} y={r.planar[1]:.5f} theta={r.planar[2]:.5f}"
            print(f"t={r.t:.3f} {pose} fitness={q.fitness:.3f} points={q.points} {q.source}", flush=True)

    results, bag = track_bag(args.bag, scene, config, on_frame=show)
    if bag.damage and not args.allow_damaged:
        raise InputError(args.bag, None, f"{bag.damage}; {len(results)} frames before it were readable, "
                                         "nothing written (--allow-damaged writes them)")
    write_text(args.output, csv_text(results))
    kept = sum(r.trusted for r in results)
    print(f"wrote {args.output}: {kept} of {len(results)} frames trusted")
    if bag.damage:
        print(f"apo track: warning: {args.bag}: {bag.damage}; wrote the {len(results)} frames before it",
              file=sys.stderr)
    problem = diagnose(results)
    if problem:
        raise InputError(args.bag, "tracking", f"{problem}: too few trusted frames to model (wrote them to {args.output})")
    return 0
