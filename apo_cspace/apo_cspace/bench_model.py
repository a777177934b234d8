"""``apo bench model``: the modeling engine on scripted and physically simulated demonstrations.

Per cell (generator x split x scene x frames x sigma) it prints what users meet
(``apo_cspace.evaluate``): contact accuracy on frames clear of transitions (mean and worst
demonstration), free frames labelled in contact, the sequence of runs of 3 frames or more,
corrected/raw RMS (mean ratio and demonstrations worse than raw, position and theta), the
expected calibration error of ``p_state`` (n/a when the model gives none), ms per observation
cold and warm (medians) and the slowest build; then one summary line per generator, split
and sigma. Each model is built in a child process with a time limit, so one that would run
for minutes counts as a timeout instead of stalling the bench.

Scripted cells use the bundled motions (``synth.generate``) with the noise seeded from the
split's seeds; both generators' scenes get tolerances of 2-3 sigma. The held-out seeds
(``synth.seeds``) are never used for tuning.
"""

import math
import multiprocessing
import os
import statistics
import time

import numpy as np

from apo_contacts.cli_bench import machine_line

SIGMAS = (0.2, 0.5, 1.0)  # mm; theta sigma per synth.physical.SIGMA_LEVELS


def register(parser):
    """Modeling engine: accuracy clear of transitions, false contacts, run sequences, RMS ratios, calibration, cost."""
    parser.add_argument("--generator", choices=["scripted", "simulated", "both"], default="both")
    parser.add_argument("--split", choices=["tuning", "heldout", "both"], default="both")
    parser.add_argument("--seeds", type=int, default=1, help="demonstrations per cell (default 1)")
    parser.add_argument("--frames", type=int, nargs="+", default=[64, 400])
    parser.add_argument("--sigmas", type=float, nargs="+", default=list(SIGMAS), help="noise levels, mm (0.2 0.5 1.0)")
    parser.add_argument("--scenes", nargs="+", default=None, help="scene/motion names (default: all of each generator)")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds one model may take (default 120)")
    parser.add_argument("--cells", action="store_true", help="print every cell, not only the summaries")
    parser.add_argument("--estimator", choices=["select", "hmm"], default="select",
                        help="contact-state estimator to measure (as apo model --estimator; default select)")
    parser.add_argument("--extra-vertices", type=int, nargs="*", default=[],
                        help="also the cost scaling: peg-in-hole with this many more fixed vertices (e.g. 0 16 32 64)")
    parser.set_defaults(func=run)


# --- the child process that builds models -----------------------------------------------------


def _make_demo(generator, name, seed, frames, sigma_mm):
    from apo_cspace.synth.physical import SIGMA_LEVELS, simulated_demo, with_tolerances

    if generator == "simulated":
        return simulated_demo(name, seed, frames, sigma_mm)
    from apo_cspace.synth import generate, load_builtin

    scene, motion = load_builtin(name)
    rng = np.random.default_rng([int(seed), 7, int(frames), int(round(sigma_mm * 10))])
    sx, st = sigma_mm * 1e-3, math.radians(SIGMA_LEVELS[sigma_mm])
    scene = with_tolerances(scene, float(rng.uniform(2.0, 3.0)), sx, st)
    return generate(scene, motion, rng, sigma_xy=sx, sigma_theta=st, frames=frames)


def _task(generator, name, seed, frames, sigma_mm, timed, estimator="select"):
    """Build and score one model: (Score, seconds, cold s or None, warm s or None)."""
    from apo_cspace import model as model_module
    from apo_cspace.evaluate import score_model
    from apo_cspace.model import ModelParams, build_model

    demo = _make_demo(generator, name, seed, frames, sigma_mm)
    params = ModelParams.for_scene(demo.scene, estimator=estimator)
    cold = warm = None
    if timed:
        model_module._SCENES.clear()
    t0 = time.perf_counter()
    model = build_model(demo.scene, demo.t, demo.observed, params)
    seconds = time.perf_counter() - t0
    if timed:
        cold = seconds
        t0 = time.perf_counter()
        build_model(demo.scene, demo.t, demo.observed, params)
        warm = time.perf_counter() - t0
    return score_model(demo.scene, demo, model), seconds, cold, warm


def _serve(conn):
    while True:
        task = conn.recv()
        if task is None:
            return
        try:
            conn.send(("ok", _task(*task)))
        except Exception as e:  # a failing model is a result of the bench, not its end
            conn.send(("error", f"{type(e).__name__}: {e}"))


class _Worker:
    """One child process building models; killed and restarted when a model overruns."""

    def __init__(self):
        self._ctx = multiprocessing.get_context("fork")
        self._start()

    def _start(self):
        self.conn, child = self._ctx.Pipe()
        self.proc = self._ctx.Process(target=_serve, args=(child,), daemon=True)
        self.proc.start()

    def call(self, task, timeout):
        self.conn.send(task)
        if self.conn.poll(timeout):
            return self.conn.recv()
        self.proc.kill()
        self.proc.join()
        self._start()
        return ("timeout", None)

    def close(self):
        self.conn.send(None)
        self.proc.join(10)


# --- aggregation ----------------------------------------------------------------------------------


class _Cell:
    def __init__(self):
        self.scores, self.seconds, self.cold, self.warm, self.frames = [], [], [], [], []
        self.timeouts, self.errors = 0, []

    def add(self, frames, result):
        status, value = result
        if status == "timeout":
            self.timeouts += 1
            return
        if status == "error":
            self.errors.append(value)
            return
        score, seconds, cold, warm = value
        self.scores.append(score)
        self.seconds.append(seconds)
        self.frames.append(frames)
        if cold is not None:
            self.cold.append(1e3 * cold / frames)
            self.warm.append(1e3 * warm / frames)

    def merge(self, other):
        for k in ("scores", "seconds", "cold", "warm", "frames", "errors"):
            getattr(self, k).extend(getattr(other, k))
        self.timeouts += other.timeouts

    def figures(self):
        from apo_cspace.evaluate import calibration

        s = self.scores
        n = len(s) + self.timeouts + len(self.errors)
        acc = [x.clear_accuracy for x in s if math.isfinite(x.clear_accuracy)]
        free = sum(x.free_frames for x in s)
        false = sum(x.false_contacts for x in s)
        ps = [x for x in s if x.p_state is not None]
        ece = calibration(np.concatenate([x.p_state for x in ps]), np.concatenate([x.right for x in ps])) if ps else None
        slow = [sec for sec, f in zip(self.seconds, self.frames, strict=True) if f >= 400]
        return {
            "n": n,
            "acc": statistics.mean(acc) if acc else float("nan"),
            "worst": min(acc) if acc else float("nan"),
            "false": false / free if free else float("nan"),
            "runs": sum(x.runs3_ok for x in s),
            "pos": statistics.mean(x.pos_ratio for x in s) if s else float("nan"),
            "pos_worse": sum(x.pos_ratio > 1.0 for x in s),
            "th": statistics.mean(x.theta_ratio for x in s) if s else float("nan"),
            "th_worse": sum(x.theta_ratio > 1.0 for x in s),
            "ece": ece,
            "cold": statistics.median(self.cold) if self.cold else float("nan"),
            "warm": statistics.median(self.warm) if self.warm else float("nan"),
            "max400": max(slow) if slow else float("nan"),
            "timeouts": self.timeouts,
            "errors": len(self.errors),
            "pen": max((x.max_penetration_m for x in s), default=0.0),
        }


HEAD = (f"{'':<34}{'n':>4}{'clear acc':>10}{'worst':>7}{'free>c':>8}{'runs3':>7}{'pos r':>7}{'>raw':>5}"
        f"{'th r':>7}{'>raw':>5}{'ECE':>6}{'ms/obs':>8}{'warm':>7}{'max400 s':>9}{'t/o':>4}{'pen m':>9}")


def _row(label, f):
    ece = "n/a" if f["ece"] is None else f"{f['ece']:.3f}"
    bad = f"  ({f['errors']} errors)" if f["errors"] else ""
    return (f"{label:<34}{f['n']:>4}{f['acc']:>10.3f}{f['worst']:>7.2f}{100 * f['false']:>7.1f}%"
            f"{f['runs']:>4}/{f['n'] - f['timeouts'] - f['errors']:<2}{f['pos']:>7.2f}{f['pos_worse']:>5}"
            f"{f['th']:>7.2f}{f['th_worse']:>5}{ece:>6}{f['cold']:>8.3f}{f['warm']:>7.3f}{f['max400']:>9.2f}"
            f"{f['timeouts']:>4}{f['pen']:>9.1e}{bad}")


def _names(generator, wanted):
    if generator == "simulated":
        from apo_cspace.synth.scenarios import SCENES

        names = list(SCENES)
    else:
        from apo_cspace.synth import builtin_names

        names = builtin_names()
    return [n for n in names if wanted is None or n in wanted]


def run(args):
    from apo_contacts.errors import InputError
    from apo_cspace.synth.physical import SIGMA_LEVELS
    from apo_cspace.synth.seeds import split_seeds

    for s in args.sigmas:
        if s not in SIGMA_LEVELS:
            raise InputError("--sigmas", None, f"{s} is not a level ({', '.join(map(str, SIGMA_LEVELS))})")
    if not 1 <= args.seeds <= 1000:
        raise InputError("--seeds", None, "must be 1..1000")
    if args.timeout <= 0:
        raise InputError("--timeout", None, "must be positive")
    if any(f < 8 for f in args.frames):
        raise InputError("--frames", None, "frame counts must be >= 8")
    generators = ["scripted", "simulated"] if args.generator == "both" else [args.generator]
    if args.scenes:
        known = {n for g in generators for n in _names(g, None)}
        unknown = [n for n in args.scenes if n not in known]
        if unknown:
            raise InputError("--scenes", None, f"unknown {', '.join(unknown)} (have: {', '.join(sorted(known))})")
    splits = ["tuning", "heldout"] if args.split == "both" else [args.split]
    print(machine_line())
    print(f"estimator: {args.estimator}")
    load = os.getloadavg()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{args.seeds} demonstration(s) per cell; accuracy on frames clear of transitions (> 1 sigma from where "
          f"the frame's state begins and ends, not next to a change); free>c: truly free frames labelled in contact; runs3: sequence of runs of >= 3 "
          f"frames exact; pos r / th r: corrected/raw RMS (mean) and >raw: demonstrations worse than raw; ECE: "
          f"expected calibration error of p_state; ms/obs cold (features anew) and warm, medians; pen: deepest "
          f"penetration of a model's path or corrected poses; t/o: over "
          f"{args.timeout:.0f} s")
    worker = _Worker()
    t_start = time.perf_counter()
    try:
        for generator in generators:
            names = _names(generator, args.scenes)
            for split in splits:
                seeds = split_seeds(split, args.seeds)
                print(f"\n== {generator}, {split} seeds ({seeds[0]}..{seeds[-1]})")
                print(HEAD)
                by_sigma = {s: _Cell() for s in args.sigmas}
                for name in names:
                    for frames in args.frames:
                        for sigma in args.sigmas:
                            cell = _Cell()
                            for k, seed in enumerate(seeds):
                                cell.add(frames, worker.call((generator, name, seed, frames, sigma, k == 0, args.estimator),
                                                             args.timeout))
                            by_sigma[sigma].merge(cell)
                            if args.cells:
                                print(_row(f"{name} {frames} {sigma:.1f}mm", cell.figures()), flush=True)
                for sigma, cell in by_sigma.items():
                    print(_row(f"all scenes, sigma {sigma:.1f} mm", cell.figures()), flush=True)
    finally:
        worker.close()
    print(f"\nbench wall time {time.perf_counter() - t_start:.0f} s")
    print("targets (issue 10, held-out simulated): clear acc >= 0.98 every demo at 0.2 mm, >= 0.95 mean at 0.5, "
          ">= 0.85 at 1.0; free>c <= 2 %; runs3 >= 95 % at <= 0.5 mm; never worse than raw; pos r <= 0.5 at 0.5 mm; "
          "ECE <= 0.05; max400 <= 2 s; warm <= 0.5 ms/obs at 64 frames")
    if args.extra_vertices:
        _vertex_scaling(args)
    return 0


def _vertex_scaling(args):
    """ms/obs of peg-in-hole with more fixed vertices (teeth on far sides: no new contacts)."""
    from apo_cspace import model as model_module
    from apo_cspace.evaluate import score_model
    from apo_cspace.model import ModelParams, build_model
    from apo_cspace.synth import generate, peg_in_hole_with_extra_vertices

    print("cost vs polygon vertices (peg-in-hole, extra fixed vertices on its far sides, sigma 0.5 mm):")
    print(f"{'verts':>6}{'frames':>7}{'seq ok':>8}{'ms/obs':>8}{'warm':>8}")
    for extra in args.extra_vertices:
        scene, motion = peg_in_hole_with_extra_vertices(extra)
        verts = len(scene.moving.polygon) + sum(len(b.polygon) for b in scene.fixed)
        for frames in args.frames:
            demo = generate(scene, motion, np.random.default_rng(0), sigma_xy=0.0005, sigma_theta=math.radians(0.3),
                            frames=frames)
            params = ModelParams.for_scene(scene)
            model_module._SCENES.clear()
            t0 = time.perf_counter()
            model = build_model(scene, demo.t, demo.observed, params)
            cold = time.perf_counter() - t0
            t0 = time.perf_counter()
            build_model(scene, demo.t, demo.observed, params)
            warm = time.perf_counter() - t0
            ok = score_model(scene, demo, model).sequence_ok
            print(f"{verts:>6}{frames:>7}{'yes' if ok else 'NO':>8}{1e3 * cold / frames:>8.3f}{1e3 * warm / frames:>8.3f}")
