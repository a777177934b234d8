"""Hand-written demonstrations of the five classes of issue 10 (free motion in a tight
clearance, guarded approaches, leaving a wall while seated, rotating out of flush, a
clearance below the noise): exact poses through waypoints, contacts from exact geometry."""

import numpy as np

from apo_contacts.detect import true_contacts
from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json
from apo_cspace.synth import peg_in_hole_with_clearance

HALF = 0.01  # peg half width (m)
FLOOR = -0.05  # hole floor y (m)


def scene(clearance_per_side, sigma):
    """The bundled peg-in-hole with ``clearance_per_side`` (m) and tolerances of 3 sigma."""
    d = peg_in_hole_with_clearance(2 * clearance_per_side).to_json()
    d["tolerances"] = {"ve": 3 * sigma, "vv": 3 * sigma, "ee_angle": 0.02, "ee_offset": 3 * sigma}
    return scene_from_json(d)


def through(waypoints, counts):
    """Poses (N, 3): from waypoint k to k + 1 in counts[k] frames, minimum-jerk timing."""
    out = [np.asarray(waypoints[0], dtype=float)[None]]
    for (a, b), m in zip(zip(waypoints[:-1], waypoints[1:], strict=True), counts, strict=True):
        s = np.linspace(0.0, 1.0, m + 1)[1:]
        s = s**3 * (10 - 15 * s + 6 * s**2)
        out.append(np.asarray(a, dtype=float) + s[:, None] * (np.asarray(b, dtype=float) - np.asarray(a, dtype=float)))
    return np.concatenate(out)


def linear(a, b, m):
    """m poses after a, evenly to b (a slow guarded creep)."""
    s = np.linspace(0.0, 1.0, m + 1)[1:]
    return np.asarray(a, dtype=float) + s[:, None] * (np.asarray(b, dtype=float) - np.asarray(a, dtype=float))


def demo(sc, poses, sigma, seed, dt=0.05):
    """(t, observed, true contact sets) with noise sigma (m) in x, y and sigma / rho in theta."""
    table = FeatureTable(sc)
    rng = np.random.default_rng(seed)
    noise = rng.normal(0.0, sigma, poses.shape)
    noise[:, 2] /= table.m_radius
    truth = true_contacts(table, poses, eps=1e-7)
    return dt * np.arange(len(poses)), poses + noise, truth


def free_in_clearance(frames=68, clearance=0.0004):
    """Class 1: down a slot ``clearance`` wider than the peg on each side, touching nothing."""
    return through([(0.0, 0.01, 0.0), (0.0, -0.03, 0.0)], [frames - 1])


def guarded_approach(frames=64):
    """Class 2: a fast approach to 2 mm above the floor, a slow creep onto it, rest."""
    fast = frames // 2
    slow = frames // 6
    a = through([(0.0, -0.035, 0.0), (0.0, FLOOR + 0.002, 0.0)], [fast - 1])
    b = linear(a[-1], (0.0, FLOOR, 0.0), slow)
    rest = np.repeat(b[-1:], frames - fast - slow, axis=0)
    return np.concatenate([a, b, rest])


def leave_wall(frames=64, clearance=0.0005, leave=0.0007, last=6):
    """Class 3: seated on the floor against the right wall, then ``leave`` (m) away from it."""
    x0 = clearance
    seated = np.repeat([[x0, FLOOR, 0.0]], frames - last, axis=0)
    away = through([(x0, FLOOR, 0.0), (x0 - leave, FLOOR, 0.0)], [last])[1:]
    return np.concatenate([seated, away])


def rotate_out(frames=64, angle=0.0314, out=3):
    """Class 4: flush on the floor, turned by ``angle`` about its right bottom corner (which stays
    on the floor) for ``out`` frames, half of it in the frames next to them."""
    before = (frames - out) // 2
    after = frames - out - before

    def about_corner(a):  # clockwise by a: the left corner lifts, the right one stays at (HALF, FLOOR)
        return np.array([HALF - np.cos(a) * HALF, FLOOR + np.sin(a) * HALF, -a])

    flush = about_corner(0.0)
    tilt = np.array([about_corner(angle)] * out)
    return np.concatenate([np.repeat(flush[None], before, axis=0), tilt, np.repeat(flush[None], after, axis=0)])


def slide_on_wall(frames=24, clearance=0.00015):
    """Class 5: down the hole flush on the right wall, ``clearance`` from it on the other side."""
    return through([(clearance, -0.02, 0.0), (clearance, -0.045, 0.0)], [frames - 1])
