"""``apo bench execution --worlds``: execution in worlds that are not the demonstration's.

Each run takes one demonstration (the wall-following insertion at a clearance, or a bundled
demo), models it, and executes the model in a world whose fixed parts are displaced by a
rigid motion of a given size (offset in a random direction, rotation of a random sign about
the world origin; world.displacement_at) and, optionally, with the part held turned. The same
world serves every method: position mode, hybrid (force-reference) mode, each with and without
monitoring, and the raw and Savitzky-Golay-smoothed observations (position mode, penetration
check off, no monitoring). Success: the final pose within 1 mm / 1.15 deg of the demonstration's
true final pose moved by the same rigid motion, not jammed, not stopped. Per offset and method:
success rate (Wilson 95%), median peak and mean contact force, jams, stops, recoveries, runs
that failed without a stop event ("silent"); at offset 0, the monitor's false alarms (runs with
any deviation event). Every (source, offset, seed) draws its own noise and world.
"""

import math
import os
import time

import numpy as np

from apo_execution.bench import GOAL_TOL_M, GOAL_TOL_RAD, SAVGOL_ORDER, SAVGOL_WINDOW, cell_seed, wilson

METHODS = ("position", "hybrid", "position+monitor", "hybrid+monitor", "raw", "savgol")
OFFSETS_MM = (0.0, 1.0, 2.0)
ROTATION_DEG = 0.5  # the fixtures' rotation at every non-zero offset
CLEARANCES_MM = (1.0, 0.6, 0.2)
GRID_NOISE = (0.0002, math.radians(0.1))


def add_arguments(parser):
    parser.add_argument("--worlds", action="store_true",
                        help="execution in displaced worlds (offset, rotation, grasp) instead of the parts above")
    parser.add_argument("--offsets", type=float, nargs="+", default=list(OFFSETS_MM), metavar="MM",
                        help="--worlds: fixture offsets [mm]")
    parser.add_argument("--rotation", type=float, default=ROTATION_DEG, metavar="DEG",
                        help="--worlds: fixture rotation at every non-zero offset [deg]")
    parser.add_argument("--grasp", type=float, default=0.0, metavar="DEG",
                        help="--worlds: the part held turned by this much at every non-zero offset [deg]")
    parser.add_argument("--seeds", type=int, default=1, help="--worlds: runs per (source, offset)")
    parser.add_argument("--sources", choices=("grid", "bundled", "both"), default="grid",
                        help="--worlds: the wall-following insertion at 1.0/0.6/0.2 mm clearance, the bundled "
                             "demos, or both")
    parser.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS),
                        help="--worlds: which executions to run")
    parser.add_argument("--plot", metavar="PNG", help="--worlds: write success against offset here")


def world_items(args):
    """(source kind, key, seed, offset mm, rotation deg, grasp deg, methods) of every run."""
    from apo_cspace.synth import builtin_names

    units = []
    if args.sources in ("grid", "both"):
        units += [("grid", (c, *GRID_NOISE)) for c in CLEARANCES_MM]
    if args.sources in ("bundled", "both"):
        units += [("bundled", n) for n in builtin_names()]
    out = []
    for kind, key in units:
        for off in args.offsets:
            rot, grasp = (args.rotation, args.grasp) if off > 0 else (0.0, 0.0)
            for seed in range(args.seeds):
                out.append((kind, key, seed, float(off), float(rot), float(grasp), tuple(args.methods)))
    return out


def _label(kind, key):
    return key if kind == "bundled" else f"insertion {key[0]:.1f}mm"


def run_world(item):
    """One demonstration, one world, every method -> record."""
    from apo_contacts.features import FeatureTable
    from apo_cspace.model import ModelParams, build_model
    from apo_execution.bench import demo_of
    from apo_execution.config import ExecConfig, MonitorSettings, Tolerances
    from apo_execution.execute import execute
    from apo_execution.modelio import model_from_json, path_from_poses
    from apo_execution.smooth import savgol
    from apo_execution.world import displacement_at

    kind, key, seed, off, rot, grasp, methods = item
    clock = time.perf_counter()
    scene, demo, sxy = demo_of(kind, key, seed)
    table = FeatureTable(scene)
    coords = (kind, key, seed) if kind == "bundled" else (kind, int(round(key[0] * 1e3)), seed)
    rng = np.random.default_rng(cell_seed("world", *coords[:2], int(round(off * 1e3)), int(round(rot * 1e3)),
                                          int(round(grasp * 1e3)), seed))
    world = displacement_at(rng, off * 1e-3, math.radians(rot), math.radians(grasp))
    model = build_model(scene, demo.t, demo.observed, ModelParams.for_scene(scene, sxy))
    paths = {"model": model_from_json(model.to_json(), "model", table),
             "raw": path_from_poses(demo.t, demo.observed, "raw"),
             "savgol": path_from_poses(demo.t, savgol(demo.observed, SAVGOL_WINDOW, SAVGOL_ORDER), "savgol")}
    strict = Tolerances(goal_position_m=GOAL_TOL_M, goal_theta_rad=GOAL_TOL_RAD)
    loose = Tolerances(goal_position_m=GOAL_TOL_M, goal_theta_rad=GOAL_TOL_RAD, max_penetration_m=math.inf)
    rec = {"source": _label(kind, key), "seed": seed, "offset_mm": off, "rotation_deg": rot, "grasp_deg": grasp,
           "world": world.to_json()}
    for m in methods:
        base = m if m in ("raw", "savgol") else "model"
        mode = "hybrid" if m.startswith("hybrid") else "position"
        cfg = ExecConfig(mode=mode, tol=strict if base == "model" else loose,
                         monitor=MonitorSettings(enabled=m.endswith("+monitor")))
        t0 = time.perf_counter()
        res, _ = execute(scene, paths[base], cfg, goal=demo.true_poses[-1], world=world)
        ev = res.get("monitor", [])
        devs = [e for e in ev if e["deviation"] != "recovered"]
        rec[m] = {k: res.get(k) for k in ("success", "jammed", "stopped", "refused", "peak_contact_force_n",
                                          "mean_contact_force_n", "duration_s")}
        rec[m].update(final_error_m=(res["final_error"] or {}).get("position_m"),
                      events=len(ev), deviations=[e["deviation"] for e in devs],
                      recoveries=sum(e["action"].startswith(("recover", "localize")) for e in devs),
                      stop_event=bool(ev) and ev[-1]["action"] == "stop", wall_s=time.perf_counter() - t0)
    rec["wall_s"] = time.perf_counter() - clock
    return rec


def _pool_map(fn, items, jobs):
    import sys

    start, out = time.perf_counter(), []
    if jobs <= 1:
        for it in items:
            out.append(fn(it))
            print(f"  worlds: {len(out)}/{len(items)} runs, {(time.perf_counter() - start) / 60:.1f} min",
                  file=sys.stderr, flush=True)
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        for rec in pool.map(fn, items):
            out.append(rec)
            print(f"  worlds: {len(out)}/{len(items)} runs, {(time.perf_counter() - start) / 60:.1f} min",
                  file=sys.stderr, flush=True)
    return out


def summarize(records, methods):
    """{offset: {method: row}} over the records (printed as one table per offset)."""
    table = {}
    for off in sorted({r["offset_mm"] for r in records}):
        rs = [r for r in records if r["offset_mm"] == off]
        rot = rs[0]["rotation_deg"]
        grasp = rs[0]["grasp_deg"]
        print(f"\n  offset {off:.1f} mm, rotation {rot:.2f} deg, grasp {grasp:.2f} deg ({len(rs)} worlds)")
        print(f"    {'method':<17} {'success':>8} {'95% interval':>13} {'peak N med':>10} {'mean N med':>10} "
              f"{'jams':>4} {'stops':>5} {'recov':>5} {'silent':>6} {'alarms':>6}")
        table[off] = {}
        for m in methods:
            xs = [r[m] for r in rs if m in r]
            n = len(xs)
            if not n:
                continue
            ok = sum(bool(x["success"]) for x in xs)
            lo, hi = wilson(ok, n)
            peak = [x["peak_contact_force_n"] for x in xs if not x["refused"]]
            mean = [x["mean_contact_force_n"] for x in xs if not x["refused"]]
            failed = [x for x in xs if not x["success"]]
            row = {"runs": n, "success": ok, "wilson95": [lo, hi],
                   "peak_n_median": float(np.median(peak)) if peak else float("nan"),
                   "mean_n_median": float(np.median(mean)) if mean else float("nan"),
                   "jams": sum(bool(x["jammed"]) for x in xs), "stops": sum(bool(x["stopped"]) for x in xs),
                   "recoveries": sum(x["recoveries"] for x in xs),
                   "silent_failures": sum(not x["stop_event"] for x in failed),
                   "runs_with_deviation": sum(bool(x["deviations"]) for x in xs)}
            table[off][m] = row
            mon = m.endswith("+monitor")
            print(f"    {m:<17} {100 * ok / n:7.1f}% {100 * lo:5.1f}-{100 * hi:5.1f}% {row['peak_n_median']:>10.2f} "
                  f"{row['mean_n_median']:>10.2f} {row['jams']:>4} {row['stops']:>5} {row['recoveries']:>5} "
                  f"{row['silent_failures'] if mon else '-':>6} {row['runs_with_deviation'] if mon else '-':>6}",
                  flush=True)
        sources = sorted({r.get("source", "") for r in rs})
        if len(sources) > 1:
            print(f"    by source: {' | '.join(sources)}")
            for m in methods:
                cells = []
                for src in sources:
                    xs = [r[m] for r in rs if r.get("source", "") == src and m in r]
                    cells.append(f"{sum(bool(x['success']) for x in xs)}/{len(xs)}")
                    table[off].setdefault(m, {}).setdefault("by_source", {})[src] = cells[-1]
                print(f"      {m:<17} {' | '.join(cells)}")
    return table


def plot(table, methods, path, title):
    """Success rate against offset per method, Wilson 95% bars (PNG, atomic)."""
    import tempfile

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    offs = sorted(table)
    for k, m in enumerate(methods):
        pts = [(o, table[o][m]) for o in offs if m in table[o]]
        if not pts:
            continue
        x = np.array([o for o, _ in pts]) + 0.03 * (k - len(methods) / 2)
        y = np.array([r["success"] / r["runs"] for _, r in pts])
        lo = np.maximum(y - np.array([r["wilson95"][0] for _, r in pts]), 0.0)
        hi = np.maximum(np.array([r["wilson95"][1] for _, r in pts]) - y, 0.0)
        ax.errorbar(x, 100 * y, yerr=100 * np.vstack([lo, hi]), marker="o", capsize=3, label=m)
    ax.set_xlabel("fixture offset [mm]")
    ax.set_ylabel("success [%] (Wilson 95%)")
    ax.set_ylim(-5, 105)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def run(args):
    """The --worlds bench: runs, tables, optional plot and JSON."""
    from apo_contacts.cli_bench import machine_line

    start = time.perf_counter()
    print(machine_line(), flush=True)
    items = world_items(args)
    print(f"\nexecution in displaced worlds: {len(items)} worlds x {len(args.methods)} methods; success = within "
          f"{GOAL_TOL_M * 1e3:.1f} mm, {math.degrees(GOAL_TOL_RAD):.2f} deg of the true final pose moved with the "
          f"fixtures, not jammed, not stopped", flush=True)
    recs = _pool_map(run_world, items, args.jobs)
    table = summarize(recs, args.methods)
    out = {"design": {"offsets_mm": args.offsets, "rotation_deg": args.rotation, "grasp_deg": args.grasp,
                      "seeds": args.seeds, "sources": args.sources, "methods": args.methods},
           "table": {str(k): v for k, v in table.items()}, "runs": recs}
    out["wall_s"] = time.perf_counter() - start
    if args.output:
        from apo_cspace.io import write_json

        write_json(args.output, out)
    if args.plot:
        plot(table, args.methods, args.plot, f"displaced worlds ({args.sources}, rotation {args.rotation:.2f} deg)")
        print(f"\n  plot -> {args.plot}")
    print(f"\nbench took {out['wall_s'] / 60:.1f} min ({args.jobs} worker processes)", flush=True)
    return 0
