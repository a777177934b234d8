"""``apo model`` (observations -> model JSON) and ``apo plot`` (model -> PNG figures)."""

import os
import sys

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_contacts.inputs.model import load_model_json
from apo_contacts.outputs import all_or_none, check_output, check_output_dir
from apo_contacts.scene import load_scene
from apo_cspace.io import LogLimits, read_log, write_json

PROGRESS_MIN_FRAMES = 2000  # shorter logs finish before a progress line would help


def register(parser):
    """Model a demonstration: scene + observation CSV -> model JSON (formats.md)."""
    parser.add_argument("--scene", required=True, help="scene JSON")
    parser.add_argument("--observations", required=True, help="observation CSV (t,x,y,theta)")
    parser.add_argument("--output", required=True, help="model JSON to write")
    parser.add_argument("--sigma", type=float, default=None, help="observation noise in metres (default: scene ve tolerance / 2.5)")
    parser.add_argument("--estimator", choices=("select", "hmm"), default="select",
                        help="contact states: per-frame selection and its corrective passes (select), or decided by "
                             "evidence over time with probabilities (hmm, estimator.py)")
    parser.add_argument("--plot", metavar="DIR", default=None, help="also write the Figure 13/14 style PNGs into DIR")
    parser.add_argument("--quiet", action="store_true", help="no summary")
    parser.add_argument("--max-observations", type=int, default=LogLimits.max_observations, metavar="N",
                        help="refuse a longer log up front (default %(default)s)")
    parser.add_argument("--max-rate-hz", type=float, default=LogLimits.max_rate_hz, metavar="HZ",
                        help="refuse a log whose median frame rate is higher (default %(default)g)")
    parser.set_defaults(func=run_model)


def _limits(args):
    if not args.max_observations > 0:
        raise InputError("--max-observations", None, "must be a positive number of rows")
    if not (np.isfinite(args.max_rate_hz) and args.max_rate_hz > 0):
        raise InputError("--max-rate-hz", None, "must be a positive number of Hz")
    return LogLimits(args.max_observations, args.max_rate_hz)


def run_model(args):
    from apo_cspace.model import ModelParams, build_model, max_penetration

    if args.sigma is not None and not (np.isfinite(args.sigma) and 0 < args.sigma <= 0.1):
        raise InputError("--sigma", None, "must be a positive number of metres up to 0.1")
    limits = _limits(args)
    check_output(args.output, "model")
    if args.plot:
        check_output_dir(args.plot, "plot folder")
    scene = load_scene(args.scene)
    log = read_log(args.observations, limits)
    t, poses = log.t, log.poses
    if log.wraps and not args.quiet:
        print(f"apo model: {args.observations}: theta unwrapped ({log.wraps} jumps of 2 pi undone)")
    params = ModelParams.for_scene(scene, args.sigma, estimator=args.estimator)
    show = (lambda s, d, n: print(f"apo model: {s} {d}/{n}", file=sys.stderr)) if len(t) >= PROGRESS_MIN_FRAMES else None
    model = build_model(scene, t, poses, params, progress=show)
    data = model.to_json()
    with all_or_none():  # the model and its pictures, or nothing
        write_json(args.output, data)
        pictures = []
        if args.plot:
            from apo_cspace.plot import plot_model

            pictures = plot_model(scene, data, poses, args.plot)
    if not args.quiet:
        per_obs = 1e3 * model.timing["total_s"] / len(t)
        print(f"apo model: {scene.name}: {len(t)} observations, {len(model.segments)} segments, "
              f"{model.timing['total_s'] * 1e3:.1f} ms ({per_obs:.3f} ms/observation)")
        for line in model.summary_lines():
            print(line)
        print(f"  max penetration of path: {max_penetration(scene, model):.2e} m; written {args.output}")
        for p in pictures:
            print(f"  picture: {p}")
    return 0


def register_plot(parser):
    """Draw a model: Figure 13 (path in c-space) and Figure 14 (part in the scene) as PNG."""
    parser.add_argument("--scene", required=True)
    parser.add_argument("--model", required=True, help="model JSON written by apo model")
    parser.add_argument("--observations", default=None, help="observation CSV to overlay (default: the model's corrected poses)")
    parser.add_argument("--out", default=".", help="output folder")
    parser.set_defaults(func=run_plot)


def run_plot(args):
    from apo_cspace.plot import plot_model

    check_output_dir(args.out, "output folder")
    scene = load_scene(args.scene)
    checked = load_model_json(args.model, FeatureTable(scene), scene.name, complete=True)
    model = checked.plot_json()
    if args.observations:
        obs = read_log(args.observations, LogLimits(max(len(checked.obs_t), LogLimits.max_observations), np.inf)).poses
        if len(obs) != len(checked.obs_t):
            raise InputError(args.observations, None, f"{len(obs)} rows but the model has {len(checked.obs_t)} observations")
    else:
        obs = checked.corrected
    stem = os.path.splitext(os.path.basename(args.model))[0]
    with all_or_none():
        written = plot_model(scene, model, obs, args.out, stem=stem)
    for p in written:
        print(p)
    return 0
