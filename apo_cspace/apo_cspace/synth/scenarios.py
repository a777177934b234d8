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
    depth = top_y - floor_y
    y1 = top_y - rng.uniform(0.25, 0.4) * depth
    hand.add([wall_side * 0.7 * c, y1, 0.0], rng.uniform(0.5, 0.8), name="descend-free")
    hand.add([xw, y1 - 0.001, bias], rng.uniform(0.4, 0.7), "creep", "guarded-onto-wall")
    y2 = floor_y + rng.uniform(0.2, 0.3) * depth
    hand.add([xw, y2, bias], rng.uniform(0.6, 1.0), name="slide-down-wall")
    if out_of_flush:
        tilt = wall_side * rng.uniform(0.3, 0.7) * 2 * c / max(top_y - y2, 0.01)
        hand.add([xw, y2 - 0.001, tilt], rng.uniform(0.2, 0.35), name="rotate-out-of-flush")
        hand.add([xw, y2 - 0.002, bias], rng.uniform(0.2, 0.35), name="back-flush")
    hand.add([xw, floor_y + APPROACH_M, bias], rng.uniform(0.3, 0.6), name="slide-down-wall")
    hand.add([xw, floor_y - press, bias], _guard_time(rng, press), "creep", "guarded-onto-floor")


def _descend_and_seat(hand, rng, c, top_y, floor_y, press):
    """From inside the top of a slot (x = 0 +- c): slide down a wall or hover down the middle,
    reach the floor by a guarded approach, seat against a wall, leave it while seated."""
    side = 1.0 if rng.random() < 0.5 else -1.0
    if rng.random() < 0.5:
        _wall_slide(hand, rng, c, top_y, floor_y, side, press)
    else:
        xh = rng.uniform(-0.4, 0.4) * c
        hand.add([xh, floor_y + rng.uniform(0.003, 0.006), 0.0], rng.uniform(0.8, 1.3), name="hover-down")
        hand.add([xh, floor_y + APPROACH_M, 0.0], rng.uniform(0.2, 0.4), name="hover")
        hand.add([xh, floor_y - press, 0.0], _guard_time(rng, press), "creep", "guarded-onto-floor")
    hand.add(None, rng.uniform(0.2, 0.5), "hold", "pause")
    _seat_and_leave(hand, rng, c, floor_y, side, press)


def _onto_top_and_in(hand, rng, c, press):
    """Tilted reach onto the top left of a slot (x < -(w/2 + c), y = 0), a guarded approach,
    a pause and maybe a slip, a slide over the corner into the slot, straightening in."""
    h = PEG_W / 2 + c
    th0 = hand.start[2]
    low = PEG_W / 2 * math.sin(th0)  # the peg's lowest corner above its origin, tilted
    x1 = rng.uniform(-0.035, -0.022)
    hand.add([x1, low + APPROACH_M, th0], rng.uniform(0.8, 1.3), name="reach")
    hand.add([x1, low - press, th0], _guard_time(rng, press), "creep", "guarded-onto-top")
    hand.add(None, rng.uniform(0.1, 0.4), "hold", "pause")
    if rng.random() < 0.5:  # a small slip along the surface
        hand.add([x1 + rng.uniform(3e-4, 1e-3), low - press, th0], rng.uniform(0.05, 0.1), name="slip")
    x2 = -h + PEG_W / 2 * math.cos(th0) + rng.uniform(5e-4, 2e-3)
    hand.add([x2, low - press - 0.002, th0], rng.uniform(0.8, 1.3), name="slide-over-corner")
    hand.add([rng.uniform(-0.3, 0.3) * c, -0.012, 0.0], rng.uniform(1.0, 1.5), name="straighten-in")


def _peg_start(rng, name, tilt):
    hand = HandPath(name, np.array([rng.uniform(-0.07, -0.05), rng.uniform(0.02, 0.04), tilt]))
    hand.tremor = _tremor(rng)
    return hand


def peg_in_hole(rng, clearance):
    """Tilted approach onto the left top, slide into the hole over the corner, straighten,
    then down a wall (with a rotation out of flush) or hovering down the middle; seat against
    a wall and leave it while seated."""
    hand = _peg_start(rng, "peg-in-hole", rng.uniform(0.06, 0.2))
    press = rng.uniform(5e-4, 1.5e-3)
    _onto_top_and_in(hand, rng, clearance, press)
    _descend_and_seat(hand, rng, clearance, 0.0, -0.05, press)
    return peg_in_hole_scene(clearance), hand


def u_slot_scene(clearance):
    h = PEG_W / 2 + clearance
    block = [[-0.05, -0.045], [0.05, -0.045], [0.05, 0.0], [h, 0.0], [h, -0.03], [-h, -0.03], [-h, 0.0], [-0.05, 0.0]]
    return _scene("sim-u-slot", _peg(), [{"name": "block", "polygon": block}])


def u_slot(rng, clearance):
    """The peg-in-hole motion into the slot of one non-convex U-shaped block, mirrored (from
    the right, tilted the other way), 30 mm deep."""
    hand = _peg_start(rng, "u-slot", rng.uniform(0.06, 0.2))
    press = rng.uniform(5e-4, 1.5e-3)
    _onto_top_and_in(hand, rng, clearance, press)
    _descend_and_seat(hand, rng, clearance, 0.0, -0.03, press)
    return u_slot_scene(clearance), hand.mirrored()


CHAMFER = 0.008  # m: the 45-degree chamfer's width and depth


def chamfered_hole_scene(clearance):
    h = PEG_W / 2 + clearance
    block = [[-0.06, -0.05], [0.06, -0.05], [0.06, 0.0], [h + CHAMFER, 0.0], [h, -CHAMFER], [h, -0.04],
             [-h, -0.04], [-h, -CHAMFER], [-h - CHAMFER, 0.0], [-0.06, 0.0]]
    return _scene("sim-chamfered-hole", _peg(), [{"name": "block", "polygon": block}])


def chamfered_hole(rng, clearance):
    """Off-centre above a 45-degree chamfered hole, a guarded approach until a corner lands on
    the chamfer, pressed down so the peg slides along the chamfer into the hole (self-centring),
    then down to the floor, seated and leaving the wall."""
    c = clearance
    h = PEG_W / 2 + c
    side = 1.0 if rng.random() < 0.5 else -1.0
    th = rng.uniform(-0.03, 0.03)
    off = side * rng.uniform(0.003, 0.006)
    hand = HandPath("chamfered-hole", np.array([off + rng.uniform(-0.02, 0.02), rng.uniform(0.03, 0.05), th]))
    hand.tremor = _tremor(rng)
    # the corner on the chamfer's side meets it where x + w/2 = h + CHAMFER + y (right side)
    y_touch = abs(off) + PEG_W / 2 - h - CHAMFER
    press = rng.uniform(5e-4, 1.5e-3)
    hand.add([off, y_touch + APPROACH_M + 0.002, th], rng.uniform(0.8, 1.3), name="reach")
    hand.add([off, y_touch + APPROACH_M, th], rng.uniform(0.3, 0.6), name="hover-above")
    hand.add([off, y_touch - press, th], _guard_time(rng, press), "creep", "guarded-onto-chamfer")
    hand.add(None, rng.uniform(0.1, 0.4), "hold", "pause")
    hand.add([off * 0.6, -CHAMFER - 0.004, 0.0], rng.uniform(0.8, 1.4), name="slide-down-chamfer")
    hand.add([rng.uniform(-0.3, 0.3) * c, -CHAMFER - 0.008, 0.0], rng.uniform(0.5, 0.9), name="into-the-hole")
    _descend_and_seat(hand, rng, c, -CHAMFER, -0.04, press)
    return chamfered_hole_scene(c), hand


def tilted_jam(rng, clearance):
    """The paper's Figure 8: a steeply tilted peg lowered into the hole mouth until its side
    rests on one corner and its bottom edge on the other (jammed), pressed and wiggled there,
    then rocked upright and pushed in, down to the floor and seated."""
    c = clearance
    h = PEG_W / 2 + c
    th0 = rng.uniform(0.5, 0.75)
    # jammed: the left side on the left corner, the bottom edge on the right corner; the
    # lowest corner v0 is then the right-angle apex over the mouth (-h, 0)-(h, 0)
    v0 = np.array([-h + 2 * h * math.sin(th0) ** 2, -2 * h * math.sin(th0) * math.cos(th0)])
    jam = v0 + PEG_W / 2 * np.array([math.cos(th0), math.sin(th0)])
    hand = HandPath("tilted-jam", np.array([jam[0] + rng.uniform(-0.01, 0.01), rng.uniform(0.03, 0.045), th0]))
    hand.tremor = _tremor(rng)
    press = rng.uniform(5e-4, 1.5e-3)
    above = rng.uniform(0.003, 0.005)
    hand.add([jam[0], jam[1] + above + APPROACH_M, th0], rng.uniform(0.8, 1.3), name="reach")
    deep = jam[1] - rng.uniform(0.003, 0.006)
    hand.add([jam[0], deep, th0], _guard_time(rng, above), "creep", "guarded-into-the-mouth")
    hand.add(None, rng.uniform(0.4, 0.8), "hold", "jammed")
    wig = math.radians(rng.uniform(0.5, 1.5))
    hand.add([jam[0], deep, th0 + wig], rng.uniform(0.2, 0.4), name="wiggle")
    hand.add([jam[0], deep, th0 - wig], rng.uniform(0.3, 0.5), name="wiggle")
    hand.add([jam[0], deep, th0], rng.uniform(0.2, 0.4), name="wiggle")
    hand.add([rng.uniform(-0.3, 0.3) * c, -0.015, 0.0], rng.uniform(1.5, 2.2), name="rock-upright")
    _descend_and_seat(hand, rng, c, 0.0, -0.05, press)
    return peg_in_hole_scene(c), hand


APEX_HALF_ANGLE = math.radians(20.0)
APEX_LENGTH = 0.05


def apex_corner_scene(clearance):
    w = APEX_LENGTH * math.tan(APEX_HALF_ANGLE)
    tri = {"name": "wedge", "polygon": [[0.0, 0.0], [w, APEX_LENGTH], [-w, APEX_LENGTH]]}
    corner = [[-0.02, -0.02], [0.12, -0.02], [0.12, 0.0], [0.0, 0.0], [0.0, 0.1], [-0.02, 0.1]]
    return _scene("sim-apex-corner", tri, [{"name": "corner", "polygon": corner}])


def apex_corner(rng, clearance):
    """A triangle (apex at its origin) brought down to the floor, hovering ``clearance`` above
    it on the way, a guarded approach, slid apex-first into the inner corner, pivoted there
    about the apex (vv) until an edge lies flush on the floor and back, then lifted away."""
    base = -math.pi / 4  # the triangle's axis along the corner's bisector
    th0 = base + rng.uniform(-0.15, 0.15)
    x0 = rng.uniform(0.006, 0.012)
    hand = HandPath("apex-corner", np.array([rng.uniform(0.03, 0.05), rng.uniform(0.03, 0.05), th0]))
    hand.tremor = _tremor(rng)
    press = rng.uniform(5e-4, 1.5e-3)
    hand.add([x0 + 0.006, clearance + 0.002, th0], rng.uniform(0.8, 1.2), name="reach")
    hand.add([x0 + 0.003, clearance, th0], rng.uniform(0.4, 0.7), name="hover-above-floor")
    hand.add([x0, -press, th0], _guard_time(rng, press), "creep", "guarded-onto-floor")
    hand.add(None, rng.uniform(0.1, 0.3), "hold", "pause")
    hand.add([-press, -press, th0], rng.uniform(0.8, 1.2), name="slide-into-corner")
    hand.add(None, rng.uniform(0.2, 0.4), "hold", "pause-in-corner")
    free = math.pi / 4 - APEX_HALF_ANGLE  # pivot freedom either way before an edge lies flush
    up = base + rng.uniform(0.4, 0.8) * free
    hand.add([-press, -press, up], rng.uniform(0.6, 1.0), name="pivot-toward-wall")
    flush = base - free - rng.uniform(0.003, 0.01)  # past flush: the edge presses on the floor
    hand.add([-press, -press, base - 0.7 * free], rng.uniform(0.8, 1.2), name="pivot-toward-floor")
    hand.add([-0.5 * press, -2 * press, flush], rng.uniform(0.5, 0.8), name="pivot-onto-floor")
    hand.add(None, rng.uniform(0.3, 0.6), "hold", "flush-on-floor")
    hand.add([-press, -press, base + rng.uniform(-0.3, 0.3) * free], rng.uniform(0.6, 1.0), name="pivot-back")
    hand.add([0.015, 0.02, base], rng.uniform(0.8, 1.2), name="lift-away")
    return apex_corner_scene(clearance), hand


SCENES = {
    "peg-in-hole": peg_in_hole,
    "chamfered-hole": chamfered_hole,
    "apex-corner": apex_corner,
    "u-slot": u_slot,
    "tilted-jam": tilted_jam,
}
