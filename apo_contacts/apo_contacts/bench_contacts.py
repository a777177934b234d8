"""``apo bench contacts``: median time per pose of contact detection and penetration depth.

Scenes: the formats.md peg-in-hole, and the same task with rounded corners so the peg and
the two blocks have 8, 16 or 32 vertices each. Poses are random and near contact (inside
and just above the hole, small tilts), from a seeded generator.
"""

import math
import time

import numpy as np

from apo_contacts.cli_bench import machine_line
from apo_contacts.collision import penetration_depth
from apo_contacts.detect import detect_contacts, detect_pairs
from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json

HALF_W, HEIGHT = 0.01, 0.06  # peg, m
GAP_HALF, DEPTH, FLOOR = 0.0105, 0.05, 0.08  # hole half width, depth, floor thickness, m
ROUND = 0.002  # corner radius of the rounded variants, m


def _arc(cx, cy, r, a0, a1, k):
    a = np.linspace(a0, a1, k)
    return [[cx + r * math.cos(t), cy + r * math.sin(t)] for t in a]


def scene_data(n_vertices=None):
    """Scene JSON: the formats.md peg-in-hole (None) or a rounded variant with n_vertices per part."""
    if n_vertices is None:
        peg = [[-HALF_W, 0.0], [HALF_W, 0.0], [HALF_W, HEIGHT], [-HALF_W, HEIGHT]]
        left = [[-0.10, -DEPTH], [-GAP_HALF, -DEPTH], [-GAP_HALF, 0.0], [-0.10, 0.0]]
    else:
        if n_vertices < 8 or n_vertices % 4:
            raise ValueError("n_vertices must be a multiple of 4, at least 8")
        k, r, h = n_vertices // 4, ROUND, HALF_W
        peg = (
            _arc(-h + r, r, r, math.pi, 1.5 * math.pi, k)
            + _arc(h - r, r, r, 1.5 * math.pi, 2 * math.pi, k)
            + _arc(h - r, HEIGHT - r, r, 0.0, 0.5 * math.pi, k)
            + _arc(-h + r, HEIGHT - r, r, 0.5 * math.pi, math.pi, k)
        )
        mouth = _arc(-GAP_HALF - r, -r, r, 0.0, 0.5 * math.pi, n_vertices - 3)
        left = [[-0.10, -DEPTH], [-GAP_HALF, -DEPTH], *mouth, [-0.10, 0.0]]
    right = [[-x, y] for x, y in reversed(left)]
    floor = [[-0.10, -DEPTH - FLOOR], [0.10, -DEPTH - FLOOR], [0.10, -DEPTH], [-0.10, -DEPTH]]
    name = "peg-in-hole" if n_vertices is None else f"peg-in-hole-{n_vertices}v"
    return {
        "name": name,
        "moving": {"name": "peg", "polygon": peg},
        "fixed": [
            {"name": "left", "polygon": left},
            {"name": "right", "polygon": right},
            {"name": "floor", "polygon": floor},
        ],
        "tolerances": {"ve": 0.001, "vv": 0.001, "ee_angle": 0.02, "ee_offset": 0.001},
    }


def near_contact_poses(n, rng):
    """(n, 3) poses in and just above the hole: x ~ N(0, 0.5 mm), y ~ U[-50.5, 2] mm, theta ~ N(0, 0.01)."""
    return np.column_stack(
        [rng.normal(0.0, 0.0005, n), rng.uniform(-DEPTH - 0.0005, 0.002, n), rng.normal(0.0, 0.01, n)]
    )


def _median_us_per_pose(fn, poses, repeats):
    fn(poses)  # warm caches (per-table constants, prepared geometry)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(poses)
        times.append(time.perf_counter() - t0)
    per = np.array(times) / len(poses) * 1e6
    return float(np.median(per)), float(per.min()), float(per.max())


FUNCTIONS = {
    "detect_pairs": lambda t: lambda q: detect_pairs(t, q),
    "detect_contacts": lambda t: lambda q: detect_contacts(t, q),
    "penetration_depth": lambda t: lambda q: penetration_depth(t, q),
}


def run(frames=(64, 400), repeats=7, sizes=(None, 8, 16, 32), seed=0):
    """Time each function on each scene and pose count; list of result rows (dicts)."""
    rows = []
    rng = np.random.default_rng(seed)
    for size in sizes:
        table = FeatureTable(scene_from_json(scene_data(size)))
        for n in frames:
            poses = near_contact_poses(n, rng)
            pairs = detect_pairs(table, poses)
            depth = penetration_depth(table, poses)
            for name, make in FUNCTIONS.items():
                med, lo, hi = _median_us_per_pose(make(table), poses, repeats)
                rows.append(
                    {
                        "scene": table.scene.name,
                        "moving_vertices": len(table.mv),
                        "fixed_vertices": len(table.fv),
                        "poses": n,
                        "function": name,
                        "median_us_per_pose": med,
                        "min_us_per_pose": lo,
                        "max_us_per_pose": hi,
                        "pairs_per_pose": sum(map(len, pairs)) / n,
                        "colliding_fraction": float(np.mean(depth > 1e-6)),
                    }
                )
    return rows


def format_rows(rows):
    """Text table of run() rows."""
    head = f"{'scene':<20} {'mv':>3} {'fv':>4} {'poses':>5} {'function':<18} {'median us/pose':>15} {'(min-max)':>17}"
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['scene']:<20} {r['moving_vertices']:>3} {r['fixed_vertices']:>4} {r['poses']:>5} "
            f"{r['function']:<18} {r['median_us_per_pose']:>15.2f} "
            f"({r['min_us_per_pose']:.2f}-{r['max_us_per_pose']:.2f})"
        )
    seen = {}
    for r in rows:
        seen[(r["scene"], r["poses"])] = r
    lines.append("")
    for (scene, n), r in seen.items():
        lines.append(
            f"{scene} x {n} poses: {r['pairs_per_pose']:.2f} raw pairs/pose, "
            f"{100 * r['colliding_fraction']:.0f}% colliding (> 1e-6 m)"
        )
    return "\n".join(lines)


def _cli(args):
    rows = run(frames=tuple(args.frames), repeats=args.repeats)
    print(machine_line())
    print(f"median of {args.repeats} runs, time per pose = time of one vectorized call / poses")
    print(format_rows(rows))
    return 0


def register(parser):
    """Contact detection and penetration depth: median time per pose."""
    parser.add_argument("--frames", type=int, nargs="+", default=[64, 400], help="pose counts (default 64 400)")
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per row (default 7)")
    parser.set_defaults(func=_cli)
