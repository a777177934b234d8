"""Randomised hand motions in the five simulated scenes (``SCENES``), one per seed.

Each ``<scene>(rng, clearance)`` returns ``(scene, hand)``: the scene with the drawn
clearance (per side, m) and a commanded ``HandPath`` a careful person might perform:
minimum-jerk reaches, guarded approaches (``creep``) onto surfaces, presses (the command
goes ``press`` m into a surface), slides, pauses, small slips, hovering in the clearance
without touching, brief rotations out of flush and leaving a wall while seated. The
commands only aim: which contacts arise, and when, is decided by the simulation
(``contactsim``), never declared here.
"""

import math

import numpy as np

from apo_contacts.scene import scene_from_json
from apo_cspace.synth.handmotion import HandPath

PEG_W, PEG_H = 0.02, 0.06  # m: the peg of the peg scenes (body frame: bottom centre at the origin)
APPROACH_M = 0.002  # m: a guarded approach covers its last 2 mm slowly
TOL = {"ve": 0.001, "vv": 0.001, "ee_angle": 0.02, "ee_offset": 0.001}  # replaced per noise level


def _peg():
    w = PEG_W / 2
    return {"name": "peg", "polygon": [[-w, 0.0], [w, 0.0], [w, PEG_H], [-w, PEG_H]]}


def _scene(name, moving, fixed):
    return scene_from_json({"name": name, "moving": moving, "fixed": fixed, "tolerances": dict(TOL)})


def _guard_time(rng, press):
    """Duration of a creep leg of 2 mm + press whose first 2 mm take 0.9-1.6 s (5-9 frames of a
    64-frame demonstration, 30-55 of a 400-frame one)."""
    return float(rng.uniform(0.9, 1.6)) * (APPROACH_M + press) / APPROACH_M


def _tremor(rng):
    """A slow hand tremor: two sinusoids of 10-25 um and 0.005-0.01 deg per coordinate."""
    return tuple(
        (np.array([rng.uniform(1e-5, 2.5e-5), rng.uniform(1e-5, 2.5e-5), math.radians(rng.uniform(0.005, 0.01))]),
         rng.uniform(0.3, 1.5, 3), rng.uniform(0, 2 * np.pi, 3))
        for _ in range(2)
    )


def peg_in_hole_scene(clearance):
    h = PEG_W / 2 + clearance
    return _scene(
        "sim-peg-in-hole",
        _peg(),
        [
            {"name": "left", "polygon": [[-0.10, -0.05], [-h, -0.05], [-h, 0.0], [-0.10, 0.0]]},
            {"name": "right", "polygon": [[h, -0.05], [0.10, -0.05], [0.10, 0.0], [h, 0.0]]},
            {"name": "floor", "polygon": [[-0.10, -0.08], [0.10, -0.08], [0.10, -0.05], [-0.10, -0.05]]},
        ],
    )


def _seat_and_leave(hand, rng, c, floor_y, wall_side, press):
    """Seated on the floor: slide onto a wall, pause, then slide away from it while seated."""
    x, y, th = hand.end
    hand.add([wall_side * (c + press), floor_y - press, 0.0], rng.uniform(0.5, 0.9), name="slide-to-wall")
    hand.add(None, rng.uniform(0.2, 0.5), "hold", "pause-seated")
    away = wall_side * (c - rng.uniform(0.3, 0.7) * 2 * c)
    hand.add([away, floor_y - press, 0.0], rng.uniform(0.4, 0.8), name="leave-wall-seated")
    hand.add(None, rng.uniform(0.3, 0.6), "hold", "rest")


def _wall_slide(hand, rng, c, top_y, floor_y, wall_side, press, out_of_flush=True):
    """Press onto a wall (x = wall_side * c) part way down, slide down it, rotate out of flush
    for a moment, then a guarded approach onto the floor while still on the wall."""
    xw = wall_side * (c + press)
    # the hand holds the part by its bottom: a slight torque keeps the side flush on the wall
    bias = -wall_side * math.radians(rng.uniform(0.2, 0.5))
    y1 = top_y - rng.uniform(0.012, 0.02)
    hand.add([wall_side * (c - 0.3 * c), y1, 0.0], rng.uniform(0.5, 0.8), name="descend-free")
    hand.add([xw, y1 - 0.001, bias], rng.uniform(0.4, 0.7), "creep", "guarded-onto-wall")
    y2 = floor_y + rng.uniform(0.01, 0.016)
    hand.add([xw, y2, bias], rng.uniform(0.6, 1.0), name="slide-down-wall")
    if out_of_flush:
        depth = max(top_y - y2, 0.01)
        tilt = wall_side * rng.uniform(0.3, 0.7) * 2 * c / depth
        hand.add([xw, y2 - 0.001, tilt], rng.uniform(0.2, 0.35), name="rotate-out-of-flush")
        hand.add([xw, y2 - 0.002, bias], rng.uniform(0.2, 0.35), name="back-flush")
    y3 = floor_y + APPROACH_M
    hand.add([xw, y3, bias], rng.uniform(0.3, 0.6), name="slide-down-wall")
    hand.add([xw, floor_y - press, bias], _guard_time(rng, press), "creep", "guarded-onto-floor")


def peg_in_hole(rng, clearance):
    """Tilted approach onto the left top, slide into the hole over the corner, straighten,
    hover down the clearance, then either slide down a wall (with a rotation out of flush) or
    approach the floor in the middle; seat against a wall and leave it while seated."""
    scene = peg_in_hole_scene(clearance)
    c = clearance
    h = PEG_W / 2 + c
    th0 = rng.uniform(0.06, 0.2)
    hand = HandPath("peg-in-hole", np.array([rng.uniform(-0.07, -0.05), rng.uniform(0.02, 0.04), th0 + rng.uniform(-0.05, 0.05)]))
    hand.tremor = _tremor(rng)
    low = PEG_W / 2 * math.sin(th0)  # the peg's lowest corner above its origin, tilted
    press = rng.uniform(5e-4, 1.5e-3)
    x1 = rng.uniform(-0.035, -0.022)
    hand.add([x1, low + APPROACH_M, th0], rng.uniform(0.8, 1.3), name="reach")
    hand.add([x1, low - press, th0], _guard_time(rng, press), "creep", "guarded-onto-top")
    hand.add(None, rng.uniform(0.1, 0.4), "hold", "pause")
    if rng.random() < 0.5:  # a small slip along the surface
        hand.add([x1 + rng.uniform(3e-4, 1e-3), low - press, th0], rng.uniform(0.05, 0.1), name="slip")
    x2 = -h + PEG_W / 2 * math.cos(th0) + rng.uniform(5e-4, 2e-3)
    hand.add([x2, low - press - 0.002, th0], rng.uniform(0.8, 1.3), name="slide-over-corner")
    hand.add([rng.uniform(-0.3, 0.3) * c, -0.012, 0.0], rng.uniform(1.0, 1.5), name="straighten-in")
    side = 1.0 if rng.random() < 0.5 else -1.0
    if rng.random() < 0.5:
        _wall_slide(hand, rng, c, 0.0, -0.05, side, press)
    else:
        xh = rng.uniform(-0.4, 0.4) * c
        hand.add([xh, -0.05 + rng.uniform(0.003, 0.006), 0.0], rng.uniform(0.8, 1.3), name="hover-down")
        hand.add([xh, -0.05 + APPROACH_M, 0.0], rng.uniform(0.2, 0.4), name="hover")
        hand.add([xh, -0.05 - press, 0.0], _guard_time(rng, press), "creep", "guarded-onto-floor")
    hand.add(None, rng.uniform(0.2, 0.5), "hold", "pause")
    _seat_and_leave(hand, rng, c, -0.05, side, press)
    return scene, hand


SCENES = {
    "peg-in-hole": peg_in_hole,
}
