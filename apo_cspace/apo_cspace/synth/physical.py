"""Physically simulated demonstrations: a hand trajectory through quasi-static compliant contact.

``simulate(scene, hand, frames, ...) -> Demo`` runs a commanded ``HandPath`` through
``contactsim`` on a fine time grid (the frame times included), reads the true contact sets
off the exact geometry at 1e-7 m (``true_contacts``, reduced per formats.md), records per
frame the distance (metric dx^2 + dy^2 + (rho dtheta)^2) from its true pose to the
configurations of the fine path where its true contact state begins and ends, and observes the frames
with Gaussian noise; ``corrupt`` adds 2 % outlier jumps, dropped runs and uneven sampling.

``simulated_demo(scene_name, seed, frames, sigma_mm)`` is one demonstration of the bench's
sets: the motion and clearance come from (scene, seed) alone, the noise and the scene's
tolerances (2-3 sigma) from (scene, seed, frames, sigma). ``simulated_demos(split, ...)``
yields many (seeds: ``apo_cspace.synth.seeds``).
"""

import functools
import math

import numpy as np

from apo_contacts.contacts import format_contact_set
from apo_contacts.detect import true_contacts
from apo_contacts.features import FeatureTable
from apo_contacts.scene import Tolerances
from apo_cspace.synth.contactsim import ContactSim
from apo_cspace.synth.demo import Demo, Segment
from apo_cspace.synth.scenarios import SCENES
from apo_cspace.synth.seeds import split_seeds

SIGMA_LEVELS = {0.2: 0.1, 0.5: 0.3, 1.0: 0.6}  # position sigma (mm) -> theta sigma (deg)
FINE_STEP = 1e-4  # m: the commanded pose moves at most this much between fine instants
OUTLIER_FRACTION = 0.02
EXACT = 1e-7  # m: contact threshold of the ground truth


def _frame_times(total, frames, rng, corrupt):
    """``frames`` times on [0, total]; corrupted: jittered spacing and 1-3 dropped runs."""
    drops = []
    if corrupt:
        drops = [int(rng.integers(2, max(3, frames // 25) + 1)) for _ in range(int(rng.integers(1, 4)))]
    n = frames + sum(drops)
    t = np.linspace(0.0, total, n)
    if corrupt:
        dt = total / (n - 1)
        t[1:-1] += rng.uniform(-0.3, 0.3, n - 2) * dt
    keep = np.ones(n, dtype=bool)
    for size in drops:
        for _ in range(20):  # a run away from the ends and from other dropped runs
            a = int(rng.integers(2, n - size - 2))
            if keep[a - 1 : a + size + 1].all():
                keep[a : a + size] = False
                break
    t = t[keep]
    return t[:frames] if len(t) > frames else t


def _segments(t, poses, contacts):
    segs, first = [], 0
    for i in range(1, len(t) + 1):
        if i == len(t) or contacts[i] != contacts[first]:
            cs = contacts[first]
            segs.append(Segment(len(segs), format_contact_set(cs), cs, first, i - 1, float(t[first]), float(t[i - 1]),
                                poses[first].copy(), poses[i - 1].copy()))
            first = i
    return segs


def transition_distance(at, fine_poses, fine_contacts, rho):
    """Distance (N,) from the fine-path poses at indices ``at`` to the configurations where
    their own true contact state begins and ends (both sides of each change on the fine
    path); inf when the state never changes."""
    change = np.array([k for k in range(1, len(fine_contacts)) if fine_contacts[k] != fine_contacts[k - 1]], dtype=int)
    at = np.asarray(at, dtype=int)
    out = np.full(len(at), np.inf)
    if not len(change):
        return out
    w = np.array([1.0, 1.0, rho])
    pos = np.searchsorted(change, at, side="right")  # changes at or before each frame
    for bound in (pos - 1, pos):  # the change that began the frame's run, the one that ends it
        ok = (bound >= 0) & (bound < len(change))
        k = change[bound[ok]]
        q = fine_poses[at[ok]]
        for side in (k - 1, k):
            d = np.sqrt(np.sum(((q - fine_poses[side]) * w) ** 2, axis=1))
            out[ok] = np.minimum(out[ok], d)
    return out


def simulate_path(scene, hand, times=()):
    """The part's motion under ``hand``: (grid t, poses, true contact sets) on the fine grid,
    which includes every time of ``times``."""
    sim = ContactSim(scene)
    grid = np.unique(np.concatenate([hand.fine_times(FINE_STEP, sim.rho), *[np.asarray(t, float) for t in times]]))
    poses = sim.follow(hand.sample(grid))
    return grid, poses, true_contacts(FeatureTable(scene), poses, EXACT)


def observe(scene, hand, fine, t, rng, sigma_xy, sigma_theta, corrupt=False, seed=None):
    """A Demo observing the simulated ``fine`` path (grid t, poses, contacts) at times t (on the
    grid): Gaussian noise, and with ``corrupt`` 2 % outlier jumps of 8-20 sigma."""
    grid, poses, fine_contacts = fine
    at = np.searchsorted(grid, t)
    if not np.array_equal(grid[at], t):
        raise ValueError("frame times must lie on the simulation grid")
    true_poses = poses[at]
    contacts = [fine_contacts[k] for k in at]
    noise = np.column_stack([rng.normal(0, sigma_xy, (len(t), 2)), rng.normal(0, sigma_theta, len(t))])
    outlier = np.zeros(len(t), dtype=bool)
    if corrupt:
        n_out = max(1, int(round(OUTLIER_FRACTION * len(t))))
        outlier[rng.choice(len(t), n_out, replace=False)] = True
        k = int(outlier.sum())
        ang = rng.uniform(0, 2 * np.pi, k)
        mag = rng.uniform(8, 20, k) * sigma_xy
        noise[outlier, 0] = mag * np.cos(ang)
        noise[outlier, 1] = mag * np.sin(ang)
        noise[outlier, 2] = rng.choice([-1.0, 1.0], k) * rng.uniform(8, 20, k) * sigma_theta
    rho = float(np.max(np.hypot(*np.asarray(scene.moving.polygon, float).T)))
    return Demo(
        scene, hand, t, true_poses, contacts, _segments(t, true_poses, contacts), true_poses + noise, outlier,
        [], sigma_xy, sigma_theta, seed, np.zeros(len(t), dtype=bool),
        source="simulated",
        transition_distance=transition_distance(at, poses, fine_contacts, rho),
        commanded=hand.sample(t),
        fine=fine,
        corrupted=bool(corrupt),
    )


def simulate(scene, hand, frames, rng, sigma_xy, sigma_theta, corrupt=False, seed=None):
    """A Demo of ``hand`` in ``scene`` with ``frames`` observations (see the module docstring);
    fills the Demo's simulated fields (commanded, transition_distance, fine, corrupted)."""
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    t = _frame_times(hand.duration, frames, rng, corrupt)
    return observe(scene, hand, simulate_path(scene, hand, [t]), t, rng, sigma_xy, sigma_theta, corrupt, seed)


def with_tolerances(scene, k, sigma_xy, sigma_theta):
    """The scene with its contact tolerances at k sigma of the noise."""
    from dataclasses import replace

    tol = Tolerances(ve=k * sigma_xy, vv=k * sigma_xy, ee_angle=1.0 - math.cos(k * sigma_theta), ee_offset=k * sigma_xy)
    return replace(scene, tolerances=tol)


BENCH_FRAMES = (64, 400)  # frame counts simulated together (one physics run serves both)


def corrupted(scene_name, seed):
    """Whether a demonstration of the sets is corrupted: every other seed, alternating between
    neighbouring scenes, so one seed per scene already has both kinds."""
    return (int(seed) + list(SCENES).index(scene_name)) % 2 == 0


def _motion(scene_name, seed):
    index = list(SCENES).index(scene_name)
    rng = np.random.default_rng([int(seed), index, 1])
    clearance = float(rng.uniform(2e-4, 1e-3))
    scene, hand = SCENES[scene_name](rng, clearance)
    return scene, hand, clearance


def _times(scene_name, seed, duration, frames):
    index = list(SCENES).index(scene_name)
    rng = np.random.default_rng([int(seed), index, 3, int(frames)])
    return _frame_times(duration, frames, rng, corrupted(scene_name, seed))


@functools.lru_cache(maxsize=32)
def _physics(scene_name, seed, frame_counts):
    scene, hand, clearance = _motion(scene_name, seed)
    times = {f: _times(scene_name, seed, hand.duration, f) for f in frame_counts}
    return scene, hand, clearance, times, simulate_path(scene, hand, list(times.values()))


def simulated_demo(scene_name, seed, frames=64, sigma_mm=0.5):
    """One demonstration of the simulated sets: motion and clearance from (scene, seed), frame
    times from (scene, seed, frames), noise and tolerances (2-3 sigma) from all four. Half
    are corrupted (outliers, dropped runs, uneven sampling; ``corrupted``)."""
    if scene_name not in SCENES:
        raise KeyError(f"no simulated scene {scene_name!r} (have: {', '.join(SCENES)})")
    if sigma_mm not in SIGMA_LEVELS:
        raise KeyError(f"sigma {sigma_mm} mm is not a level ({', '.join(map(str, SIGMA_LEVELS))})")
    counts = tuple(sorted(set(BENCH_FRAMES) | {int(frames)}))
    scene, hand, clearance, times, fine = _physics(scene_name, int(seed), counts)
    index = list(SCENES).index(scene_name)
    rng = np.random.default_rng([int(seed), index, 2, int(frames), int(round(sigma_mm * 10))])
    sigma_xy, sigma_theta = sigma_mm * 1e-3, math.radians(SIGMA_LEVELS[sigma_mm])
    scene = with_tolerances(scene, float(rng.uniform(2.0, 3.0)), sigma_xy, sigma_theta)
    demo = observe(scene, hand, fine, times[int(frames)], rng, sigma_xy, sigma_theta, corrupted(scene_name, seed), int(seed))
    demo.clearance = clearance
    return demo


def simulated_demos(split="tuning", scenes=None, frames=BENCH_FRAMES, sigmas=tuple(SIGMA_LEVELS), n=10):
    """Yield the first ``n`` seeds of a split for every scene x seed x frames x sigma (that
    order: one physics run serves a seed's frame counts and noise levels)."""
    for name in scenes or SCENES:
        for seed in split_seeds(split, n):
            for f in frames:
                for s in sigmas:
                    yield simulated_demo(name, seed, f, s)
