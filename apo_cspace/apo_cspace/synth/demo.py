"""Synthetic demonstrations: exact compliant paths sampled in time, plus observation noise."""

import math
from dataclasses import dataclass, field

import numpy as np

from apo_contacts.features import FeatureTable
from apo_cspace.synth.check import validate
from apo_cspace.synth.path import solve_motion

SIGMA_XY = 0.0005  # m, default position noise (1 sigma)
SIGMA_THETA = math.radians(0.3)  # rad, default angle noise (1 sigma)


@dataclass
class Segment:
    """Frames ``first..last`` (inclusive) of one leg, with its declared contact set."""

    leg: int
    name: str
    contacts: frozenset
    first: int
    last: int
    t_start: float
    t_end: float
    start: np.ndarray
    end: np.ndarray


@dataclass
class Demo:
    """A generated demonstration; poses are (N, 3) arrays of (x [m], y [m], theta [rad]).

    ``true_contacts[i]`` is the declared contact set of the leg frame i belongs to (legs own
    [t_start, t_end), the last leg also its end); it equals the geometric contact set except
    at frames exactly at a transition (``at_transition``), which also touch the previous leg's
    contacts. ``true_segments`` are the contact-state segments in time order: the legs that have
    frames, consecutive legs with the same set merged.
    """

    scene: object
    motion: object
    t: np.ndarray
    true_poses: np.ndarray
    true_contacts: list
    true_segments: list
    observed: np.ndarray
    outlier: np.ndarray
    legs: list = field(default_factory=list)  # every leg (also those with no frame): Segment
    sigma_xy: float = 0.0
    sigma_theta: float = 0.0
    seed: object = None
    at_transition: np.ndarray = None  # (N,) bool: frame exactly at a leg boundary (holds both legs' contacts)
    # simulated demonstrations (synth.physical) also fill these:
    source: str = "scripted"  # or "simulated"
    transition_distance: np.ndarray = None  # (N,) m: true pose to the nearest configuration where the state changes
    commanded: np.ndarray = None  # (N, 3) the hand's commanded poses
    fine: tuple = None  # (t, poses, contact sets) of the simulation's fine grid
    clearance: float = None  # m per side, of the drawn scene
    corrupted: bool = False  # outlier jumps, dropped runs and uneven sampling added


def min_jerk(tau):
    """Minimum-jerk time scaling s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1]."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def leg_time_scaling(tau, k, n_legs):
    """Progress s(tau) through leg k of n_legs: a person starts from rest, keeps moving through
    each contact change (no stop at every transition, which would make the last and first
    frames of each leg indistinguishable) and comes to rest at the end."""
    tau = np.clip(tau, 0.0, 1.0)
    if n_legs == 1:
        return min_jerk(tau)
    if k == 0:
        return tau**2 * (2.0 - tau)  # ease in: s'(0) = 0, s'(1) = 1
    if k == n_legs - 1:
        u = 1.0 - tau
        return 1.0 - u**2 * (2.0 - u)  # ease out: s'(0) = 1, s'(1) = 0
    return tau


def sample_times(total, rate=None, frames=None):
    """Frame times over [0, total]: ``frames`` evenly spaced (ends included) or every 1/rate s."""
    if rate is not None and frames is not None:
        raise ValueError("give rate or frames, not both")
    if rate is not None:
        if not rate > 0:
            raise ValueError("rate must be positive")
        n = int(math.floor(total * rate + 1e-9))
        return np.arange(n + 1) / rate
    if frames is None or frames < 2:
        raise ValueError("frames must be >= 2")
    return np.linspace(0.0, total, int(frames))


def generate(
    scene,
    motion,
    rng=None,
    sigma_xy=SIGMA_XY,
    sigma_theta=SIGMA_THETA,
    rate=None,
    frames=None,
    outliers=0.0,
    outlier_scale=10.0,
):
    """Generate a validated demonstration of ``motion`` in ``scene``.

    ``frames`` defaults to the motion's own frame count; ``rate`` (Hz) samples every 1/rate s
    instead. ``outliers`` is the fraction of frames whose noise is ``outlier_scale`` times
    larger (flagged in ``Demo.outlier``). ``rng`` is a numpy Generator or a seed.
    Raises InputError (naming the motion file and leg) when the motion is not executable.
    """
    seed = rng if not isinstance(rng, np.random.Generator) else None
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    table = FeatureTable(scene)
    paths = solve_motion(table, motion)
    starts = np.concatenate([[0.0], np.cumsum([p.leg.duration for p in paths])])
    total = float(starts[-1])
    if rate is None and frames is None:
        frames = motion.frames
    t = sample_times(total, rate, frames)
    leg_of = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(paths) - 1)
    poses = np.empty((len(t), 3))
    for k, p in enumerate(paths):
        sel = leg_of == k
        if np.any(sel):
            lam = p.lam_end * leg_time_scaling((t[sel] - starts[k]) / p.leg.duration, k, len(paths))
            poses[sel] = p.pose(lam)
    # a frame belongs to the leg that starts at or before it; one exactly at a transition (a
    # c-space vertex/edge where legs meet) gets the later leg's set and is flagged
    contacts = [paths[k].leg.contacts for k in leg_of]
    at_transition = np.array([k > 0 and abs(ti - starts[k]) < 1e-12 for ti, k in zip(t, leg_of, strict=True)])
    validate(table, motion, paths, starts, t, poses, leg_of)
    legs = []
    for k, p in enumerate(paths):
        idx = np.flatnonzero(leg_of == k)
        first, last = (int(idx[0]), int(idx[-1])) if len(idx) else (-1, -2)
        legs.append(
            Segment(
                k,
                p.leg.name,
                p.leg.contacts,
                first,
                last,
                float(starts[k]),
                float(starts[k + 1]),
                p.start.copy(),
                p.end.copy(),
            )
        )
    segments = []  # consecutive legs with the same contact set make one segment
    for s in legs:
        if s.first < 0:
            continue
        if segments and segments[-1].contacts == s.contacts:
            prev = segments[-1]
            segments[-1] = Segment(
                prev.leg, prev.name, prev.contacts, prev.first, s.last, prev.t_start, s.t_end, prev.start, s.end
            )
        else:
            segments.append(s)
    noise = np.column_stack([rng.normal(0, sigma_xy, (len(t), 2)), rng.normal(0, sigma_theta, len(t))])
    outlier = np.zeros(len(t), dtype=bool)
    n_out = int(round(outliers * len(t)))
    if n_out:
        outlier[rng.choice(len(t), n_out, replace=False)] = True
        noise[outlier] *= outlier_scale
    return Demo(
        scene,
        motion,
        t,
        poses,
        contacts,
        segments,
        poses + noise,
        outlier,
        legs,
        sigma_xy,
        sigma_theta,
        seed,
        at_transition,
    )
