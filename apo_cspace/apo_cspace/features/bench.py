"""``apo bench features``: cost of the c-space features and transition points, accuracy of transitions.

Run: ``.venv/bin/python -m apo_cspace.features.bench`` (or ``apo bench features`` once the
entry point ``features = apo_cspace.features.bench:register`` is in apo_cspace's setup.py).
Prints medians of timed repeats after warm-up runs; nothing here is asserted.
"""

import argparse
import statistics
import sys
import time

import numpy as np

from apo_contacts.contacts import Contact
from apo_contacts.features import FeatureTable

C = Contact
# Contact sets in the bundled peg-in-hole scene (v0 BL, v1 BR, v3 TL; left/v2, right/v3 the corners).
SETS = {
    "facet-ve": [C("ve", "peg/v1", "right/e3")],
    "facet-ev": [C("ev", "peg/e3", "left/v2")],
    "edge-class3": [C("ve", "peg/v1", "right/e3"), C("ev", "peg/e3", "left/v2")],
    "edge-vv": [C("vv", "peg/v1", "right/v3")],
    "edge-parallel": [C("ve", "peg/v3", "left/e1"), C("ve", "peg/v1", "right/e3")],
    "edge-class0": [C("ee", "peg/e0", "floor/e2")],
    "vertex (root)": [C("ev", "peg/e3", "left/v2"), C("vv", "peg/v1", "right/v3")],
    "vertex (ee)": [C("ee", "peg/e0", "floor/e2"), C("ve", "peg/v0", "left/e1")],
}


def register(parser):
    """c-space features: construction, projection and transition-point cost; transition accuracy."""
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per case (median reported)")
    parser.add_argument("--poses", type=int, default=1000, help="poses per vectorized call")
    parser.add_argument("--seeds", type=int, default=3, help="noise draws for the transition accuracy")
    parser.set_defaults(func=run)


def _median_s(fn, repeats, warmup=2):
    for _ in range(warmup):
        fn()
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs), min(runs), max(runs)


def _fmt(t):
    med, lo, hi = t
    return f"{med * 1e6:9.1f} us ({lo * 1e6:.1f}-{hi * 1e6:.1f})"


def run(args):
    from apo_contacts.cli_bench import machine_line
    from apo_cspace.features import FeatureCache, feature_for
    from apo_cspace.intersect import alternating_projection, transition_point
    from apo_cspace.synth import load_builtin

    print(machine_line())
    print(f"median (min-max) of {args.repeats} runs after 2 warm-up runs")
    scene, _ = load_builtin("peg-in-hole")
    table = FeatureTable(scene)
    rng = np.random.default_rng(0)
    print(f"{'feature':<15}{'feature_for':>32}{'project 1 pose':>32}{f'project+validity {args.poses}':>34}")
    for name, cs in SETS.items():
        feat = feature_for(table, cs)
        base = feat.project(np.array([[0.0, 0.01, 0.05]]))
        q = base + rng.normal(0, 1e-3, (args.poses, 3))
        build = _median_s(lambda cs=cs: feature_for(table, cs), args.repeats)
        one = _median_s(lambda f=feat, q=q: f.project(q[:1]), args.repeats)
        many = _median_s(lambda f=feat, q=q: (f.project(q), f.validity(q)), args.repeats)
        print(f"{name:<15}{_fmt(build):>32}{_fmt(one):>32}{_fmt(many):>34}")
    cache = FeatureCache(table)
    cache.get(SETS["edge-class3"])
    print(f"FeatureCache.get hit: {_fmt(_median_s(lambda: cache.get(SETS['edge-class3']), args.repeats))}")

    fa, fb = feature_for(table, SETS["facet-ve"]), feature_for(table, SETS["facet-ev"])
    edge = feature_for(table, SETS["edge-class3"])
    th = 0.05
    truth = edge.point([[th]])
    obs = truth + np.array([0.0, 0.003, 0.0])
    closed = _median_s(lambda: transition_point(table, fa, fb, obs, obs, cache=cache), args.repeats)
    ap = alternating_projection(fa, fb, obs[0], tol=1e-9)
    ap_t = _median_s(lambda: alternating_projection(fa, fb, obs[0], tol=1e-9), args.repeats)
    q, _ = transition_point(table, fa, fb, obs, obs, cache=cache)
    print(f"transition ve facet -> ev facet at theta {th}: closed form {_fmt(closed)}, error {np.abs(q - truth[0]).max():.1e}; "
          f"alternating projection {ap.cycles} cycles {_fmt(ap_t)}, error {np.abs(ap.q - truth[0]).max():.1e}")
    _transition_accuracy(args.seeds)
    return 0


def _transition_accuracy(seeds):
    """Median metric error of transition points on the bundled demos vs the last observation."""
    from apo_cspace.features import FeatureCache
    from apo_cspace.intersect import transition_point
    from apo_cspace.numeric import config_distance
    from apo_cspace.synth import builtin_names, generate, load_builtin

    err, last, methods = [], [], {}
    for name in builtin_names():
        scene, motion = load_builtin(name)
        table = FeatureTable(scene)
        cache = FeatureCache(table)
        for seed in range(seeds):
            demo = generate(scene, motion, rng=seed)
            segs = demo.true_segments
            for a, b in zip(segs[:-1], segs[1:], strict=False):
                ia, ib = list(range(a.first, a.last + 1))[-4:], list(range(b.first, b.last + 1))[:4]
                q, info = transition_point(
                    table, cache.get(a.contacts), cache.get(b.contacts), demo.observed[ia], demo.observed[ib],
                    t_a=demo.t[ia], t_b=demo.t[ib], cache=cache,
                )  # fmt: skip
                methods[info["method"]] = methods.get(info["method"], 0) + 1
                err.append(config_distance(q, a.end, table.m_radius)[0])
                last.append(config_distance(demo.observed[a.last], a.end, table.m_radius)[0])
    err, last = np.array(err) * 1e3, np.array(last) * 1e3
    print(f"transition accuracy, bundled demos x {seeds} seeds ({len(err)} transitions, true features, default noise): "
          f"median {np.median(err):.3f} mm (p90 {np.percentile(err, 90):.3f}) vs last observation "
          f"median {np.median(last):.3f} mm (p90 {np.percentile(last, 90):.3f}); methods {methods}")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="apo_cspace.features.bench", description=register.__doc__)
    register(parser)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
