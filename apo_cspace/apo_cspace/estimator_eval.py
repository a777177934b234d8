"""Tuning-seed check of the contact-state estimators on the simulated demonstrations.

    python -m apo_cspace.estimator_eval ESTIMATOR SEEDS FRAMES SIGMAS   (e.g. hmm 4 64 0.2,0.5,1.0)

Uses only the tuning split (synth.seeds): the held-out seeds are the bench's (``apo bench
model``). Per demonstration: contact accuracy on frames clear of transitions (true pose more
than one sigma from where its state changes, not next to a change), free frames labelled in
contact, the sequence of runs of 3 frames or more, corrected/raw RMS (position, theta), time;
then per sigma the means and, for estimator hmm, the expected calibration error of p_state.
"""

import sys
import time

import numpy as np


def _runs3(sets):
    out, start = [], 0
    for i in range(1, len(sets) + 1):
        if i == len(sets) or sets[i] != sets[start]:
            if i - start >= 3 and (not out or out[-1] != sets[start]):
                out.append(sets[start])
            start = i
    return out


def score(demo, model, sigma_m):
    """(accuracy, free->contact, sequence ok, position ratio, theta ratio, p_state, right) of one demo."""
    est = [model.segments[k].state for k in model.labels]
    truth = demo.true_contacts
    n = len(truth)
    change = np.zeros(n, dtype=bool)
    for i in range(1, n):
        if truth[i] != truth[i - 1]:
            change[i] = change[i - 1] = True
    clear = (demo.transition_distance > sigma_m) & ~change
    right = np.array([a == b for a, b in zip(est, truth, strict=True)])
    acc = float(right[clear].mean()) if clear.any() else float("nan")
    free = np.flatnonzero(clear & np.array([not s for s in truth]))
    fc = float(np.mean([bool(est[i]) for i in free])) if len(free) else float("nan")

    def pos(q):
        return np.sqrt(np.mean(np.sum((q[:, :2] - demo.true_poses[:, :2]) ** 2, axis=1)))

    def th(q):
        return np.sqrt(np.mean((q[:, 2] - demo.true_poses[:, 2]) ** 2))

    p = model.p_state[clear] if model.p_state is not None else np.zeros(0)
    return (acc, fc, _runs3(est) == _runs3(truth), pos(model.corrected) / pos(demo.observed),
            th(model.corrected) / th(demo.observed), p, right[clear])


def expected_calibration_error(p, right, bins=10):
    p, right = np.asarray(p, dtype=float), np.asarray(right, dtype=float)
    k = np.minimum((p * bins).astype(int), bins - 1)
    return float(sum((k == b).mean() * abs(p[k == b].mean() - right[k == b].mean()) for b in range(bins) if (k == b).any()))


def main(argv=None):
    from apo_cspace.model import ModelParams, build_model
    from apo_cspace.synth.physical import simulated_demo
    from apo_cspace.synth.scenarios import SCENES
    from apo_cspace.synth.seeds import split_seeds

    argv = sys.argv[1:] if argv is None else argv
    est, n = argv[0], int(argv[1])
    frames = [int(x) for x in argv[2].split(",")]
    sigmas = [float(x) for x in argv[3].split(",")]
    rows, ps, rs = [], [], []
    for name in SCENES:
        for fr in frames:
            for sg in sigmas:
                for seed in split_seeds("tuning", n):
                    demo = simulated_demo(name, seed, fr, sg)
                    clock = time.perf_counter()
                    model = build_model(demo.scene, demo.t, demo.observed, ModelParams.for_scene(demo.scene, estimator=est))
                    dt = time.perf_counter() - clock
                    acc, fc, seq, rp, rt, p, right = score(demo, model, sg * 1e-3)
                    ps += list(p)
                    rs += list(right)
                    rows.append((sg, acc, fc, seq, rp, rt, dt))
                    print(f"{name:<14}{fr:>4} {sg:.1f} s{seed:<3} acc {acc:.3f} free->contact {fc:.3f} seq {int(seq)} "
                          f"rms {rp:.2f} theta {rt:.2f} {dt:5.2f} s", flush=True)
    for sg in sigmas:
        rr = [r for r in rows if r[0] == sg]
        print(f"sigma {sg}: accuracy mean {np.nanmean([r[1] for r in rr]):.3f} min {np.nanmin([r[1] for r in rr]):.3f}, "
              f"free->contact {np.nanmean([r[2] for r in rr]):.3f}, sequence {sum(r[3] for r in rr)}/{len(rr)}, "
              f"rms worse than raw {sum(r[4] > 1 for r in rr)} (theta {sum(r[5] > 1 for r in rr)}), "
              f"mean position ratio {np.mean([r[4] for r in rr]):.2f}, slowest {max(r[6] for r in rr):.2f} s")
    if ps:
        print(f"expected calibration error {expected_calibration_error(ps, rs):.3f} over {len(ps)} clear frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
