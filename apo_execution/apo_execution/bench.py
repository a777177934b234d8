"""``apo bench execution``: physics settings, model vs raw/smoothed observations, planner ratio."""

import time

import numpy as np


def register(parser):
    """Execution benchmark: physics check, success rates and forces, planning vs modeling time."""
    parser.add_argument("--part", choices=("physics", "all"), default="all", help="which part to run")
    parser.set_defaults(func=run)


def run(args):
    from apo_contacts.cli_bench import machine_line

    print(machine_line(), flush=True)
    physics_check()
    return 0


def physics_check():
    """Jam position and penetration of a 1 mm-offset insertion at 1 kHz/50 N vs 240 Hz/500 N."""
    from apo_contacts.scene import scene_from_json
    from apo_execution.config import GantryLimits, SimSettings
    from apo_execution.sim import GantrySim

    half = 0.01025  # 0.25 mm per side
    scene = scene_from_json({
        "name": "slot", "moving": {"name": "peg", "polygon": [[-0.01, 0], [0.01, 0], [0.01, 0.04], [-0.01, 0.04]]},
        "fixed": [{"name": "left", "polygon": [[-0.05, -0.03], [-half, -0.03], [-half, 0], [-0.05, 0]]},
                  {"name": "right", "polygon": [[half, -0.03], [0.05, -0.03], [0.05, 0], [half, 0]]}]})
    print("physics: 1 mm x offset into a 0.25 mm-per-side slot, commanded 22 mm/s down for 2 s + 0.5 s hold")
    print(f"  {'dt':>8} {'force cap':>9} {'final y mm':>10} {'max pen mm':>10} {'peak N':>8} {'x real time':>11}")
    for dt, cap in ((1e-3, 50.0), (1 / 240, 500.0), (1 / 240, 50.0)):
        sim = GantrySim(scene, GantryLimits(max_force=(cap, cap, 2.0), max_velocity=(1.0, 1.0, 1.0)),
                        SimSettings(time_step_s=dt), start=(0.001, 0.015, 0.0))
        n = int(round(2.5 / dt))
        pen = peak = 0.0
        t0 = time.perf_counter()
        for k in range(n):
            t = k * dt
            y = 0.015 - 0.022 * min(t, 2.0)
            sim.command((0.001, y, 0.0), (0.0, -0.022 if t < 2.0 else 0.0, 0.0))
            sim.step()
            f, _, d = sim.contact_force()
            pen, peak = max(pen, d), max(peak, f)
        wall = time.perf_counter() - t0
        y = sim.peg_pose()[1]
        sim.close()
        print(f"  {dt * 1e3:6.2f}ms {cap:7.0f} N {y * 1e3:10.3f} {pen * 1e3:10.4f} {peak:8.1f} {2.5 / wall:10.0f}x",
              flush=True)
    print("  geometric jam limit: final y = 0.000 mm")
    return np.nan
