"""``apo model`` (observations -> model JSON) and ``apo plot`` (model -> PNG figures)."""

import os
import sys

import numpy as np

from apo_contacts.errors import InputError, read_json
from apo_contacts.scene import load_scene
from apo_cspace.io import read_observations, write_json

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
    parser.set_defaults(func=run_model)


def run_model(args):
    from apo_cspace.model import ModelParams, build_model, max_penetration

    scene = load_scene(args.scene)
    t, poses = read_observations(args.observations)
    if args.sigma is not None and not (np.isfinite(args.sigma) and args.sigma > 0):
        raise InputError("--sigma", None, "must be a positive number of metres")
    params = ModelParams.for_scene(scene, args.sigma, estimator=args.estimator)
    show = (lambda s, d, n: print(f"apo model: {s} {d}/{n}", file=sys.stderr)) if len(t) >= PROGRESS_MIN_FRAMES else None
    model = build_model(scene, t, poses, params, progress=show)
    data = model.to_json()
    write_json(args.output, data)
    if not args.quiet:
        per_obs = 1e3 * model.timing["total_s"] / len(t)
        print(f"apo model: {scene.name}: {len(t)} observations, {len(model.segments)} segments, "
              f"{model.timing['total_s'] * 1e3:.1f} ms ({per_obs:.3f} ms/observation)")
        for line in model.summary_lines():
            print(line)
        print(f"  max penetration of path: {max_penetration(scene, model):.2e} m; written {args.output}")
    if args.plot:
        from apo_cspace.plot import plot_model

        for p in plot_model(scene, data, poses, args.plot):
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

    scene = load_scene(args.scene)
    model = read_json(args.model, "model")
    for key in ("observations", "segments", "path"):
        if not isinstance(model.get(key), list) or not model[key]:
            raise InputError(args.model, key, "missing or empty")
    if args.observations:
        _, obs = read_observations(args.observations)
        if len(obs) != len(model["observations"]):
            raise InputError(args.observations, None, f"{len(obs)} rows but the model has {len(model['observations'])} observations")
    else:
        obs = np.array([o["corrected"] for o in model["observations"]])
    stem = os.path.splitext(os.path.basename(args.model))[0]
    for p in plot_model(scene, model, obs, args.out, stem=stem):
        print(p)
    return 0
