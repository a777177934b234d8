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
"""

import math
import os
import time

import numpy as np

GOAL_TOL_M = 1e-3  # bench success: within 1 mm and 1.15 deg of the true final pose
GOAL_TOL_RAD = 0.02
CLEARANCES_MM = (1.0, 0.6, 0.4, 0.2)  # total clearance of the hole (hole width - peg width)
NOISE = ((0.0002, math.radians(0.1)), (0.0005, math.radians(0.3)), (0.001, math.radians(0.6)))
SAVGOL_WINDOW, SAVGOL_ORDER = 9, 2
GRID_MOTION = os.path.join(os.path.dirname(__file__), "data", "bench", "peg-in-hole-wall.json")
METHODS = ("model", "model-hybrid", "model-exact", "raw", "savgol")  # exact: no standoff


def register(parser):
    """Execution benchmark: physics check, success rates and forces, planning vs modeling time."""
    parser.add_argument("--part", choices=("physics", "bundled", "grid", "planner", "all"), default="all")
    parser.add_argument("--runs", type=int, default=3, help="seeds per bundled demo and per grid cell")
    parser.add_argument("--plan-runs", type=int, default=5, help="planner attempts per clearance")
    parser.add_argument("--plan-time-limit", type=float, default=60.0, help="seconds per planner attempt")
    parser.add_argument("--plan-range", type=float, default=0.003,
                        help="RRTConnect range [m] (3 mm solved fastest of 3 mm, 10 mm, OMPL's default)")
    parser.add_argument("--output", help="also write all numbers as JSON here")
    parser.set_defaults(func=run)


def run(args):
    from apo_contacts.cli_bench import machine_line

    print(machine_line(), flush=True)
    out = {"goal_tolerance": {"position_m": GOAL_TOL_M, "theta_rad": GOAL_TOL_RAD}}
    if args.part in ("physics", "all"):
        out["physics"] = physics_check()
    model_times = {}
    if args.part in ("bundled", "all"):
        out["bundled"] = bundled(args.runs)
    if args.part in ("grid", "all"):
        out["grid"], model_times = grid(args.runs)
    if args.part in ("planner", "all"):
        out["planner"] = planner(args.plan_runs, args.plan_time_limit, args.plan_range, model_times)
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
    from apo_contacts.scene import scene_from_json
    from apo_cspace.synth import load_builtin

    scene, _ = load_builtin("peg-in-hole")
    d = scene.to_json()
    peg = scene.moving.polygon
    h = 0.5 * (peg[:, 0].max() - peg[:, 0].min() + clearance_m)
    walls = {"left": [[-0.10, -0.05], [-h, -0.05], [-h, 0.0], [-0.10, 0.0]],
             "right": [[h, -0.05], [0.10, -0.05], [0.10, 0.0], [h, 0.0]]}
    for body in d["fixed"]:
        body["polygon"] = walls.get(body["name"], body["polygon"])
    d["name"] = f"peg-in-hole-{clearance_m * 1e3:.1f}mm"
    return scene_from_json(d)


def evaluate(scene, demo, sigma_xy):
    """Run one demonstration the four ways; returns {method: record, "about": the model's goal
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
    paths = {"model": model_from_json(model.to_json(), "model", table),
             "raw": path_from_poses(demo.t, demo.observed, "raw"),
             "savgol": path_from_poses(demo.t, savgol(demo.observed, SAVGOL_WINDOW, SAVGOL_ORDER), "savgol")}
    g = paths["model"].goal
    last = model.segments[-1]
    about = {"model_goal_vs_true": {"position_m": float(np.hypot(*(g[:2] - goal[:2]))),
                                    "theta_rad": float(abs(g[2] - goal[2]))},
             "final_segment": {"contacts": format_contact_set(last.state), "dimension": int(last.feature.dimension),
                               "observations": [int(last.first), int(last.last)]}}
    out = {"about": about}
    for method in METHODS:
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


def _med(v):
    return float(np.median(v)) if v else float("nan")


def _summary(label, records):
    """Print one table of per-method rates and forces; returns it as a dict.

    "of run": successes among the runs that were executed (not refused by validation);
    "refused": refused, or (raw, savgol: run anyway) would have been refused.
    """
    print(f"  {label}")
    print(f"    {'method':<13} {'runs':>4} {'success':>8} {'of run':>7} {'jammed':>6} {'refused':>7} {'peak N med':>10} "
          f"{'peak N max':>10} {'mean N med':>10} {'final err mm':>12}")
    table = {}
    for m in METHODS:
        rs = [r[m] for r in records]
        if not rs:
            continue
        n = len(rs)
        ok = sum(bool(r["success"]) for r in rs)
        jam = sum(bool(r["jammed"]) for r in rs)
        ref = sum(bool(r["refused"] or r.get("would_be_refused")) for r in rs)
        ran = [r for r in rs if not r["refused"]]
        peak = [r["peak_contact_force_n"] for r in ran]
        mean = [r["mean_contact_force_n"] for r in ran]
        err = [r["final_error"]["position_m"] * 1e3 for r in ran]
        row = {"runs": n, "success": ok, "executed": len(ran), "jammed": jam, "refused_or_would_be": ref,
               "peak_n_median": _med(peak),
               "peak_n_max": max(peak) if peak else float("nan"), "mean_n_median": _med(mean),
               "final_error_mm_median": _med(err)}
        table[m] = row
        of_run = f"{ok}/{len(ran)}"
        print(f"    {m:<13} {n:>4} {100 * ok / n:7.1f}% {of_run:>7} {jam:>6} {ref:>7} {row['peak_n_median']:>10.2f} "
              f"{row['peak_n_max']:>10.2f} {row['mean_n_median']:>10.2f} {row['final_error_mm_median']:>12.3f}",
              flush=True)
    return table


def _failure_line(label, seed, rec):
    """One line naming a run the model failed, and whether its goal or the robot was off; or None."""
    failed = [m for m in METHODS if m.startswith("model") and not rec[m]["success"]]
    if not failed:
        return None
    why = []
    for m in failed:
        r = rec[m]
        why.append(f"{m} " + ("refused" if r["refused"] else "jammed" if r["jammed"] else
                              f"ended {r['final_error']['position_m'] * 1e3:.2f} mm off"))
    a = rec["about"]
    g, fs = a["model_goal_vs_true"], a["final_segment"]
    line = (f"    failed: {label} seed {seed}: {', '.join(why)}; modeled goal {g['position_m'] * 1e3:.2f} mm, "
            f"{math.degrees(g['theta_rad']):.2f} deg from the true one; final segment {fs['contacts']} "
            f"(dim {fs['dimension']}, frames {fs['observations'][0]}-{fs['observations'][1]})")
    print(line, flush=True)
    return line


def bundled(runs):
    """Every bundled demonstration at the generator's default noise, ``runs`` seeds each."""
    from apo_cspace.synth import builtin_names, generate, load_builtin
    from apo_cspace.synth.demo import SIGMA_THETA, SIGMA_XY

    print(f"\nbundled demonstrations (noise {SIGMA_XY * 1e3:.1f} mm, {math.degrees(SIGMA_THETA):.1f} deg; "
          f"{runs} seeds; success = within {GOAL_TOL_M * 1e3:.1f} mm, {math.degrees(GOAL_TOL_RAD):.2f} deg "
          "of the true final pose, not jammed)")
    out, every = {}, []
    for name in builtin_names():
        scene, motion = load_builtin(name)
        recs = []
        for seed in range(runs):
            demo = generate(scene, motion, rng=seed)
            rec, _ = evaluate(scene, demo, SIGMA_XY)
            recs.append(rec)
        every += recs
        out[name] = {"summary": _summary(name, recs), "runs": recs}
        for seed, rec in enumerate(recs):
            _failure_line(name, seed, rec)
    out["all"] = _summary("all bundled", every)
    return out


def grid(runs):
    """Clearances x noise levels on the wall-following insertion (works down to 0.2 mm)."""
    from apo_contacts.features import FeatureTable
    from apo_cspace.synth import generate
    from apo_cspace.synth.motion import load_motion

    print(f"\ngenerated demonstrations: wall-following insertion, clearance x noise, {runs} seeds per cell")
    out, every, model_times = {}, [], {}
    for clr in CLEARANCES_MM:
        scene = clearance_scene(clr * 1e-3)
        motion = load_motion(GRID_MOTION, FeatureTable(scene))
        for sxy, sth in NOISE:
            recs = []
            for seed in range(runs):
                demo = generate(scene, motion, rng=seed, sigma_xy=sxy, sigma_theta=sth)
                rec, model_s = evaluate(scene, demo, sxy)
                model_times.setdefault(clr, []).append(model_s)
                recs.append(rec)
            every += recs
            key = f"{clr:.1f}mm sigma {sxy * 1e3:.1f}mm {math.degrees(sth):.1f}deg"
            out[key] = {"summary": _summary(f"clearance {key}", recs), "runs": recs}
            for seed, rec in enumerate(recs):
                _failure_line(key, seed, rec)
    out["all"] = _summary("all generated", every)
    return out, model_times


# --- planning vs modeling -------------------------------------------------------------------

def planner(runs, limit_s, range_m, model_times):
    """RRTConnect insertion planning time per clearance against the modeling time."""
    from apo_contacts.features import FeatureTable
    from apo_cspace.model import ModelParams, build_model
    from apo_cspace.synth import generate
    from apo_cspace.synth.motion import load_motion
    from apo_execution.plan import plan_insertion

    print(f"\nplanning vs modeling: OMPL RRTConnect in (x, y, rho*theta), range {range_m * 1e3:.0f} mm, "
          f"motion resolution 0.05 mm, apo_contacts.collision; {runs} attempts of at most {limit_s:.0f} s")
    print(f"    {'clearance':>9} {'solved':>7} {'plan s med':>10} {'plan s max':>10} {'model s med':>11} "
          f"{'ratio':>8}")
    out = {}
    for clr in CLEARANCES_MM:
        scene = clearance_scene(clr * 1e-3)
        demo = generate(scene, load_motion(GRID_MOTION, FeatureTable(scene)), rng=0)
        times = model_times.get(clr)
        if not times:
            times = []
            for _ in range(3):
                clock = time.perf_counter()
                build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, 0.0005))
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
