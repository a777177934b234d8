"""``apo bench execution``: physics settings, the model against raw and smoothed observations,
and sampling-based planning time against modeling time.

Every run executes the same demonstration three ways on the same executor: (a) the raw
observed poses, (b) the observations smoothed by a Savitzky-Golay filter, (c) the model of
apo_cspace.model.build_model: position mode (samples in contact commanded 0.02 mm off the
modeled surfaces), the same without that standoff ("model-exact"), and the hybrid
force-reference mode (same standoff; its normal force closes it where a contact is there). Success
is judged against the demonstration's true final pose with the stated tolerances. The raw
and smoothed paths penetrate the parts, so validation would refuse most of them: they are
run with the penetration check off (reported as "would be refused"); the model is run
with the full validation, a refusal counting as a failure.

Design: every run draws its noise from a seed sequence of all its cell coordinates (bundled
demo or clearance, noise level, seed), so no two runs share a draw. ``--runs`` model runs are
spread evenly over the bundled demos and, separately, over the grid cells; success rates come
with a Wilson 95% interval. The baselines (hybrid, exact, raw, savgol) make a run about five times
as slow, so they run on the first ``--baseline-runs`` of the same runs (each cell's first
seeds), and the pooled table adds the model on exactly those runs ("model, paired"). A pooled
rate is the mean over equally filled cells; its binomial (Wilson) interval is conservative for
such a stratified sample.
"""

import functools
import math
import os
import time
import zlib

import numpy as np

GOAL_TOL_M = 1e-3  # bench success: within 1 mm and 1.15 deg of the true final pose
GOAL_TOL_RAD = 0.02
CLEARANCES_MM = (1.0, 0.6, 0.4, 0.2)  # total clearance of the hole (hole width - peg width)
NOISE = ((0.0002, math.radians(0.1)), (0.0005, math.radians(0.3)), (0.001, math.radians(0.6)))
SAVGOL_WINDOW, SAVGOL_ORDER = 9, 2
GRID_MOTION = os.path.join(os.path.dirname(__file__), "data", "bench", "peg-in-hole-wall.json")
METHODS = ("model", "model-hybrid", "model-exact", "raw", "savgol")  # exact: no standoff
Z95 = 1.959963984540054  # two-sided 95% normal quantile
TARGET = 0.99  # the success rate the model should show
SEED_BASE = 20240611  # first word of every run's seed sequence
RUNS = 400  # model runs per set: 400 successes of 400 give a Wilson 95% lower bound of 99.05%
BASELINE_RUNS = 60


def register(parser):
    """Execution benchmark: physics check, success rates and forces, planning vs modeling time."""
    parser.add_argument("--part", choices=("physics", "bundled", "grid", "planner", "all"), default="all")
    parser.add_argument("--runs", type=int, default=RUNS,
                        help="model runs in the bundled set and in the grid, spread evenly over demos / cells")
    parser.add_argument("--baseline-runs", type=int, default=BASELINE_RUNS,
                        help="of those, runs also executed with hybrid, exact, raw and savgol (first seeds)")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="worker processes for the bundled and grid runs (results do not depend on it)")
    parser.add_argument("--plan-runs", type=int, default=5, help="planner attempts per clearance")
    parser.add_argument("--plan-time-limit", type=float, default=60.0, help="seconds per planner attempt")
    parser.add_argument("--plan-range", type=float, default=0.003,
                        help="RRTConnect range [m] (3 mm solved fastest of 3 mm, 10 mm, OMPL's default)")
    parser.add_argument("--output", help="also write all numbers as JSON here")
    from apo_execution.bench_worlds import add_arguments

    add_arguments(parser)
    parser.set_defaults(func=run)


def run(args):
    from apo_contacts.cli_bench import machine_line

    if args.worlds:
        from apo_execution import bench_worlds

        return bench_worlds.run(args)

    start = time.perf_counter()
    print(machine_line(), flush=True)
    out = {"goal_tolerance": {"position_m": GOAL_TOL_M, "theta_rad": GOAL_TOL_RAD},
           "design": {"runs": args.runs, "baseline_runs": args.baseline_runs, "jobs": args.jobs,
                      "seed_base": SEED_BASE}}
    if args.part in ("physics", "all"):
        out["physics"] = physics_check()
    if args.part in ("bundled", "all"):
        out["bundled"] = bundled(args.runs, args.baseline_runs, args.jobs)
    if args.part in ("grid", "all"):
        out["grid"] = grid(args.runs, args.baseline_runs, args.jobs)
    if args.part in ("planner", "all"):
        out["planner"] = planner(args.plan_runs, args.plan_time_limit, args.plan_range)
    out["wall_s"] = time.perf_counter() - start
    print(f"\nbench took {out['wall_s'] / 60:.1f} min ({args.jobs} worker processes for the runs)", flush=True)
    if args.output:
        from apo_cspace.io import write_json

        write_json(args.output, out)
    return 0


# --- physics --------------------------------------------------------------------------------

def physics_check():
    """Jam position and penetration of a 1 mm-offset insertion at 1 kHz/50 N vs 240 Hz."""
    from apo_contacts.scene import scene_from_json
    from apo_execution.config import GantryLimits, SimSettings
    from apo_execution.sim import GantrySim

    half = 0.01025  # 0.25 mm per side
    scene = scene_from_json({
        "name": "slot", "moving": {"name": "peg", "polygon": [[-0.01, 0], [0.01, 0], [0.01, 0.04], [-0.01, 0.04]]},
        "fixed": [{"name": "left", "polygon": [[-0.05, -0.03], [-half, -0.03], [-half, 0], [-0.05, 0]]},
                  {"name": "right", "polygon": [[half, -0.03], [0.05, -0.03], [0.05, 0], [half, 0]]}]})
    print("\nphysics: peg 1 mm off-centre into a 0.25 mm-per-side slot, commanded 22 mm/s down 2 s + 0.5 s hold")
    print(f"  {'dt':>8} {'force cap':>9} {'final y mm':>10} {'max pen mm':>10} {'peak N':>8} {'x real time':>11}")
    rows = []
    for dt, cap in ((1e-3, 50.0), (1 / 240, 500.0), (1 / 240, 50.0)):
        sim = GantrySim(scene, GantryLimits(max_force=(cap, cap, 2.0), max_velocity=(1.0, 1.0, 1.0)),
                        SimSettings(time_step_s=dt), start=(0.001, 0.015, 0.0))
        n = int(round(2.5 / dt))
        pen = peak = 0.0
        t0 = time.perf_counter()
        for k in range(n):
            t = k * dt
            sim.command((0.001, 0.015 - 0.022 * min(t, 2.0), 0.0), (0.0, -0.022 if t < 2.0 else 0.0, 0.0))
            sim.step()
            f, _, d = sim.contact_force()
            pen, peak = max(pen, d), max(peak, f)
        wall = time.perf_counter() - t0
        y = float(sim.peg_pose()[1])
        sim.close()
        rows.append({"dt_s": dt, "force_cap_n": cap, "final_y_m": y, "max_penetration_m": pen, "peak_n": peak,
                     "real_time_factor": 2.5 / wall})
        print(f"  {dt * 1e3:6.2f}ms {cap:7.0f} N {y * 1e3:10.3f} {pen * 1e3:10.4f} {peak:8.1f} {2.5 / wall:10.0f}x",
              flush=True)
    print("  geometric jam limit: final y = 0.000 mm (the peg rests on the slot's top face)")
    return rows


# --- demonstrations -------------------------------------------------------------------------

def clearance_scene(clearance_m):
    """The bundled peg-in-hole scene with its hole walls moved to a total clearance."""
    from apo_cspace.synth import peg_in_hole_with_clearance

    return peg_in_hole_with_clearance(clearance_m)


def wilson(successes, n, z=Z95):
    """Wilson score interval (lo, hi) of a binomial success rate; (0, 1) when n is 0."""
    if n <= 0:
        return 0.0, 1.0
    p, z2 = successes / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def versus(successes, n, target=TARGET):
    """"above", "below" or "open": where the Wilson 95% interval lies against ``target``."""
    lo, hi = wilson(successes, n)
    return "above" if lo >= target else "below" if hi < target else "open"


def verdict(successes, n, target=TARGET):
    """Whether the Wilson 95% interval shows the success rate above or below ``target`` (a phrase)."""
    return {"above": f"at least {100 * target:.0f}% shown (interval above it)",
            "below": f"below {100 * target:.0f}% (interval below it)",
            "open": f"{100 * target:.0f}% not decided (inside the interval)"}[versus(successes, n, target)]


def cell_seed(*coords):
    """Seed sequence of one run from all its cell coordinates (ints, or names hashed by crc32):
    every (demonstration or clearance, noise, seed) cell gets its own noise draw."""
    words = [zlib.crc32(c.encode()) if isinstance(c, str) else int(c) for c in coords]
    if any(w < 0 for w in words):
        raise ValueError(f"cell coordinates must be >= 0: {coords}")
    return np.random.SeedSequence([SEED_BASE, len(words), *words])


def grid_cell(clr_mm, sxy, sth):
    """Integer coordinates of a grid cell: clearance um, sigma um, sigma millidegrees."""
    return int(round(clr_mm * 1e3)), int(round(sxy * 1e6)), int(round(math.degrees(sth) * 1e3))


def per_unit(total, units):
    """Runs per demonstration or cell so that ``units`` of them give at least ``total``."""
    return max(0, -(-total // units))


def evaluate(scene, demo, sigma_xy, methods=METHODS):
    """Run one demonstration the given ways; returns {method: record, "about": the model's goal
    against the true one and its final segment}, model time (s)."""
    from apo_contacts.contacts import format_contact_set
    from apo_contacts.features import FeatureTable
    from apo_cspace.model import ModelParams, build_model
    from apo_execution.config import ExecConfig, Tolerances
    from apo_execution.execute import execute
    from apo_execution.modelio import model_from_json, path_from_poses
    from apo_execution.smooth import savgol
    from apo_execution.validate import validate

    table = FeatureTable(scene)
    goal = demo.true_poses[-1]
    strict = Tolerances(goal_position_m=GOAL_TOL_M, goal_theta_rad=GOAL_TOL_RAD)
    loose = Tolerances(goal_position_m=GOAL_TOL_M, goal_theta_rad=GOAL_TOL_RAD, max_penetration_m=math.inf)
    clock = time.perf_counter()
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, sigma_xy))
    model_s = time.perf_counter() - clock
    paths = {"model": model_from_json(model.to_json(), "model", table)}
    if "raw" in methods:
        paths["raw"] = path_from_poses(demo.t, demo.observed, "raw")
    if "savgol" in methods:
        paths["savgol"] = path_from_poses(demo.t, savgol(demo.observed, SAVGOL_WINDOW, SAVGOL_ORDER), "savgol")
    g = paths["model"].goal
    last = model.segments[-1]
    about = {"model_goal_vs_true": {"position_m": float(np.hypot(*(g[:2] - goal[:2]))),
                                    "theta_rad": float(abs(g[2] - goal[2]))},
             "final_segment": {"contacts": format_contact_set(last.state), "dimension": int(last.feature.dimension),
                               "observations": [int(last.first), int(last.last)]}}
    out = {"about": about}
    for method in methods:
        base = method.split("-")[0]
        mode = "hybrid" if method.endswith("hybrid") else "position"
        tol = strict if base == "model" else loose
        cfg = ExecConfig(mode=mode, tol=tol)
        if method.endswith("exact"):
            cfg = cfg.with_(contact_standoff_m=0.0)
        res, _ = execute(scene, paths[base], cfg, goal=goal)
        rec = {k: res.get(k) for k in ("success", "jammed", "refused", "reason", "peak_contact_force_n",
                                       "mean_contact_force_n", "final_error", "duration_s", "tracking_error")}
        if base != "model":
            _, refusal = validate(scene, paths[base], ExecConfig(), table)
            rec["would_be_refused"] = refusal is not None
        elif res.get("final"):  # how far the run ended from the model's own goal
            rec["model_goal_error_m"] = float(np.hypot(*(np.asarray(res["final"][:2]) - paths[base].goal[:2])))
        out[method] = rec
    return out, model_s


# --- runs (in this process or a pool of workers; each run its own noise draw) ------------------

@functools.cache
def _setup(kind, key):
    """Scene, motion and noise (sigma_xy, sigma_theta) of a bundled demo or a grid cell."""
    from apo_contacts.features import FeatureTable
    from apo_cspace.synth import load_builtin
    from apo_cspace.synth.demo import SIGMA_THETA, SIGMA_XY
    from apo_cspace.synth.motion import load_motion

    if kind == "bundled":
        scene, motion = load_builtin(key)
        return scene, motion, SIGMA_XY, SIGMA_THETA
    clr, sxy, sth = key
    scene = clearance_scene(clr * 1e-3)
    return scene, load_motion(GRID_MOTION, FeatureTable(scene)), sxy, sth


def run_coords(kind, key, seed):
    """The cell coordinates of one run, as ``cell_seed`` takes them (and the JSON records them)."""
    return (kind, key, seed) if kind == "bundled" else (kind, *grid_cell(*key), seed)


def demo_of(kind, key, seed):
    """The generated demonstration of one run: ``kind`` "bundled" (key: demo name) or "grid"
    (key: clearance mm, sigma_xy m, sigma_theta rad), noise from ``cell_seed`` of all coordinates."""
    from apo_cspace.synth import generate

    scene, motion, sxy, sth = _setup(kind, key)
    rng = np.random.default_rng(cell_seed(*run_coords(kind, key, seed)))
    return scene, generate(scene, motion, rng=rng, sigma_xy=sxy, sigma_theta=sth), sxy


def run_one(item):
    """One run (kind, key, seed, methods) -> its record, with model time and wall time (s)."""
    kind, key, seed, methods = item
    clock = time.perf_counter()
    scene, demo, sxy = demo_of(kind, key, seed)
    rec, model_s = evaluate(scene, demo, sxy, methods)
    rec.update(seed=seed, cell=list(run_coords(kind, key, seed)), model_s=model_s,
               wall_s=time.perf_counter() - clock)
    return rec


def run_all(items, jobs, progress=None):
    """Records of all items, in order; ``jobs`` > 1 spreads them over worker processes.
    ``progress`` (a label) prints the count done to stderr at every tenth."""
    import sys

    start = time.perf_counter()

    def report(done):
        if progress and (done == len(items) or done % max(1, len(items) // 10) == 0):
            print(f"  {progress}: {done}/{len(items)} runs, {(time.perf_counter() - start) / 60:.1f} min",
                  file=sys.stderr, flush=True)

    if jobs <= 1:
        out = []
        for it in items:
            out.append(run_one(it))
            report(len(out))
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        out = []
        for rec in pool.map(run_one, items):
            out.append(rec)
            report(len(out))
        return out


def plan_items(units, runs, baseline_runs):
    """(kind, key, seed, methods) of every run: ``runs`` model runs in all spread over the units,
    the first ``baseline_runs`` of them (spread the same way) also with every baseline."""
    n = max(1, per_unit(runs, len(units)))
    nb = min(per_unit(baseline_runs, len(units)), n)
    return [(kind, key, seed, METHODS if seed < nb else ("model",))
            for kind, key in units for seed in range(n)], n, nb


def _med(v):
    return float(np.median(v)) if v else float("nan")


def _pct(lo, hi):
    return f"{100 * lo:5.1f}-{100 * hi:5.1f}%"


def _summary(label, records, paired=False):
    """Print one table of per-method rates (Wilson 95% interval) and forces; returns it as a dict.

    Each method counts the runs that include it (the baselines run on fewer). "of run":
    successes among the runs that were executed (not refused by validation); "refused":
    refused, or (raw, savgol: run anyway) would have been refused. ``paired`` adds a row
    "model, paired": the model on exactly the runs the baselines had.
    """
    print(f"  {label}")
    print(f"    {'method':<14} {'runs':>4} {'success':>8} {'95% interval':>13} {'vs ' + format(TARGET, '.0%'):>6} {'of run':>7} {'jammed':>6} "
          f"{'refused':>7} {'peak N med':>10} {'peak N max':>10} {'mean N med':>10} {'final err mm':>12}")
    table = {}
    rows = [(m, m) for m in METHODS]
    if paired:
        rows.insert(1, ("model, paired", "model"))
    for name, m in rows:
        sub = [r for r in records if m in r and (name == m or "raw" in r)]
        rs = [r[m] for r in sub]
        if not rs or (name != m and len(rs) == sum(m in r for r in records)):
            continue
        n = len(rs)
        ok = sum(bool(r["success"]) for r in rs)
        jam = sum(bool(r["jammed"]) for r in rs)
        ref = sum(bool(r["refused"] or r.get("would_be_refused")) for r in rs)
        ran = [r for r in rs if not r["refused"]]
        peak = [r["peak_contact_force_n"] for r in ran]
        mean = [r["mean_contact_force_n"] for r in ran]
        err = [r["final_error"]["position_m"] * 1e3 for r in ran]
        lo, hi = wilson(ok, n)
        row = {"runs": n, "success": ok, "success_rate": ok / n, "wilson95": [lo, hi], "vs_target": versus(ok, n), "executed": len(ran),
               "jammed": jam, "refused_or_would_be": ref, "peak_n_median": _med(peak),
               "peak_n_max": max(peak) if peak else float("nan"), "mean_n_median": _med(mean),
               "final_error_mm_median": _med(err)}
        table[name] = row
        of_run = f"{ok}/{len(ran)}"
        print(f"    {name:<14} {n:>4} {100 * ok / n:7.1f}% {_pct(lo, hi):>13} {versus(ok, n):>6} {of_run:>7} {jam:>6} {ref:>7} "
              f"{row['peak_n_median']:>10.2f} {row['peak_n_max']:>10.2f} {row['mean_n_median']:>10.2f} "
              f"{row['final_error_mm_median']:>12.3f}", flush=True)
    return table


def _failure_line(label, seed, rec):
    """One line naming a run the model failed, and whether its goal or the robot was off; or None."""
    failed = [m for m in METHODS if m.startswith("model") and m in rec and not rec[m]["success"]]
    if not failed:
        return None
    outcomes = {}  # methods that failed the same way share one clause
    for m in failed:
        r = rec[m]
        what = (f"refused ({r['reason']})" if r["refused"] else "jammed" if r["jammed"] else
                f"ended {r['final_error']['position_m'] * 1e3:.2f} mm off")
        outcomes.setdefault(what, []).append(m)
    why = [f"{', '.join(ms)} {what}" for what, ms in outcomes.items()]
    a = rec["about"]
    g, fs = a["model_goal_vs_true"], a["final_segment"]
    line = (f"    failed: {label} seed {seed}: {', '.join(why)}; modeled goal {g['position_m'] * 1e3:.2f} mm, "
            f"{math.degrees(g['theta_rad']):.2f} deg from the true one; final segment {fs['contacts']} "
            f"(dim {fs['dimension']}, frames {fs['observations'][0]}-{fs['observations'][1]})")
    print(line, flush=True)
    return line


def _report_set(title, units, labels, items, recs, n, nb):
    """Print the per-unit tables, the failure lines, the pooled table and its verdict."""
    by_unit = {}
    for it, rec in zip(items, recs, strict=True):
        by_unit.setdefault((it[0], it[1]), []).append(rec)
    out, every = {}, []
    for unit, label in zip(units, labels, strict=True):
        rs = by_unit[unit]
        every += rs
        out[label] = {"summary": _summary(label, rs), "runs": rs}
        for rec in rs:
            _failure_line(label, rec["seed"], rec)
    out["all"] = _summary(f"all {title}", every, paired=True)
    full = [r for r in every if "raw" in r]
    wall_model = _med([r["wall_s"] for r in every if "raw" not in r])
    wall_full = _med([r["wall_s"] for r in full])
    ok = out["all"]["model"]["success"]
    lo, hi = out["all"]["model"]["wilson95"]
    print(f"  model: {ok}/{len(every)} = {100 * ok / len(every):.1f}% (95% {_pct(lo, hi).strip()}): "
          f"{verdict(ok, len(every))}")
    cost = [f"{wall_model:.2f} s model only"] * (len(full) < len(every)) + [f"{wall_full:.2f} s with the "
                                                                          "baselines"] * bool(full)
    print(f"  runs: model {n} per unit ({len(every)}); hybrid, exact, raw, savgol on the first {nb} seeds of "
          f"each, the same demonstrations ({len(full)}); median run {', '.join(cost)}", flush=True)
    return out


def bundled(runs, baseline_runs, jobs=1):
    """Every bundled demonstration at the generator's default noise: ``runs`` model runs over
    all of them, ``baseline_runs`` of those with the baselines too."""
    from apo_cspace.synth import builtin_names
    from apo_cspace.synth.demo import SIGMA_THETA, SIGMA_XY

    units = [("bundled", name) for name in builtin_names()]
    items, n, nb = plan_items(units, runs, baseline_runs)
    print(f"\nbundled demonstrations (noise {SIGMA_XY * 1e3:.1f} mm, {math.degrees(SIGMA_THETA):.1f} deg; "
          f"{n} seeds each, baselines on {nb}; success = within {GOAL_TOL_M * 1e3:.1f} mm, "
          f"{math.degrees(GOAL_TOL_RAD):.2f} deg of the true final pose, not jammed)", flush=True)
    recs = run_all(items, jobs, "bundled")
    return _report_set("bundled", units, [u[1] for u in units], items, recs, n, nb)


def grid(runs, baseline_runs, jobs=1):
    """Clearances x noise levels on the wall-following insertion (works down to 0.2 mm):
    ``runs`` model runs over all cells, ``baseline_runs`` of those with the baselines too."""
    keys = [(clr, sxy, sth) for clr in CLEARANCES_MM for sxy, sth in NOISE]
    units = [("grid", k) for k in keys]
    items, n, nb = plan_items(units, runs, baseline_runs)
    print(f"\ngenerated demonstrations: wall-following insertion, clearance x noise ({len(keys)} cells), "
          f"{n} seeds per cell, baselines on {nb}; each (clearance, noise, seed) its own noise draw", flush=True)
    recs = run_all(items, jobs, "generated")
    labels = [f"{c:.1f}mm sigma {s * 1e3:.1f}mm {math.degrees(t):.1f}deg" for c, s, t in keys]
    return _report_set("generated", units, labels, items, recs, n, nb)


# --- planning vs modeling -------------------------------------------------------------------

def planner(runs, limit_s, range_m, model_seeds=3):
    """RRTConnect insertion planning time per clearance against the modeling time (measured
    here, in this one process, on the grid's demos of that clearance: every noise level, the
    first ``model_seeds`` seeds)."""
    from apo_cspace.model import ModelParams, build_model
    from apo_execution.plan import plan_insertion

    print(f"\nplanning vs modeling: OMPL RRTConnect in (x, y, rho*theta), range {range_m * 1e3:.0f} mm, "
          f"motion resolution 0.05 mm, apo_contacts.collision; {runs} attempts of at most {limit_s:.0f} s; "
          f"model time: the grid's demos of that clearance ({len(NOISE)} noise levels x {model_seeds} seeds)")
    print(f"    {'clearance':>9} {'solved':>7} {'plan s med':>10} {'plan s max':>10} {'model s med':>11} "
          f"{'ratio':>8}")
    out = {}
    for clr in CLEARANCES_MM:
        times = []
        for sxy, sth in NOISE:
            for seed in range(model_seeds):
                scene, demo, _ = demo_of("grid", (clr, sxy, sth), seed)
                clock = time.perf_counter()
                build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, sxy))
                times.append(time.perf_counter() - clock)
        res = [plan_insertion(scene, demo.true_poses[0], demo.true_poses[-1], limit_s, range_m=range_m)
               for _ in range(runs)]
        solved = [r for r in res if r["solved"]]
        # unsolved attempts count at the time limit (a lower bound of their planning time)
        pt = [r["time_s"] if r["solved"] else limit_s for r in res]
        med_plan, med_model = float(np.median(pt)), float(np.median(times))
        ratio = med_plan / med_model
        flag = "" if len(solved) == len(res) else " (lower bound)"
        out[f"{clr:.1f}mm"] = {"solved": len(solved), "attempts": len(res), "plan_s": [r["time_s"] for r in res],
                               "plan_s_median": med_plan, "model_s_median": med_model, "ratio": ratio,
                               "checks": [r["checks"] for r in res]}
        print(f"    {clr:7.1f}mm {len(solved):>3}/{len(res):<3} {med_plan:10.2f} {max(pt):10.2f} {med_model:11.3f} "
              f"{ratio:7.1f}x{flag}", flush=True)
    return out
