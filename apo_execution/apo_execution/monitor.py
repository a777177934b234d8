"""Execution monitoring: deviations of the sensed contact state from the model's, and the
response to each (no ROS, no pybullet).

Each control step the executor gives the monitor the contacts the model expects at the
believed pose (the current segment's, and the neighbouring segments' which may come a little
early or late), what the sensors felt on each, the unexpected felt points and the total force.
Deviations and responses:

- force past ``force_limit_n`` for ``force_limit_s``: stop;
- an expected contact felt more than ``gap_tol_m`` before its predicted place (its believed
  gap is still open): the world is offset along its normal; *localize* (the command offset
  moves by that gap) and go on;
- an expected contact of the current segment not felt ``gap_tol_m`` past its predicted
  place, or the goal's contacts not felt when the path has ended: *seek* (trajectory paused,
  the command moves along minus the contacts' normals, the direction in which the model says
  they lie) until one is felt;
- an unexpected contact lasting ``grace_s``: *slide* (trajectory paused) along the contact's
  face toward the part's centre, pressing lightly, until it is gone (a corner caught on a
  wall's top beside a displaced hole drops in);
- a recovery that travels ``max_search_m``, or more than ``max_recoveries`` of them: stop.

Every deviation and its action are logged as an event {time, deviation, expected, seen,
action}; recoveries log their end too.
"""

from dataclasses import dataclass, field

import numpy as np

from apo_execution.sensing import seen_json

SEEK, SLIDE = "seek", "slide"


@dataclass
class Recovery:
    """A running recovery: kind, unit direction (2,) of the command's motion, distance moved."""

    kind: str
    direction: np.ndarray
    normal: np.ndarray = field(default_factory=lambda: np.zeros(2))  # slide: the face pressed on
    targets: tuple = ()  # seek: labels of the contacts sought
    travelled: float = 0.0
    clear_s: float = 0.0
    started: float = 0.0
    silent: bool = False  # a goal seat found within tolerance is no deviation
    pressed: float = 0.0  # slide: the command's motion along the face normal (undone at the end)


class Monitor:
    """Compares sensed and expected contacts step by step; keeps the event list."""

    def __init__(self, settings, retract_m=0.0):
        """``retract_m``: a seek that made its contact backs the command off by this much (the
        position mode's standoff: a position-controlled axis pressing on a wall is stiff)."""
        self.s = settings
        self.retract_m = retract_m
        self.events = []
        self.recovery = None
        self.recoveries = 0
        self.unexpected_s = 0.0
        self.missing_s = 0.0
        self.over_s = 0.0
        self.localized = set()
        self.seated = False

    def log(self, t, deviation, expected, seen, action, **extra):
        ev = {"time": round(float(t), 4), "deviation": deviation,
              "expected": [e.label() for e in expected], "seen": seen_json(seen), "action": action}
        ev.update(extra)
        self.events.append(ev)
        return ev

    @property
    def deviations(self):
        """Events that report a deviation (a recovery's end is no new one)."""
        return [e for e in self.events if e["deviation"] != "recovered"]

    def step(self, t, dt, cur, felt, unexpected, seen, total_n, centre, at_end, goal_expected, lag=None, pos=None,
             early=((), ())):
        """One control step. ``cur``: expected contacts of the current segment (Expected),
        ``felt`` (len(cur),) force on each, ``unexpected`` felt points matched to no expected
        contact nearby, ``centre`` (2,) the part's centre, ``at_end``: the path is finished,
        ``goal_expected``/its felt forces: the final segment's contacts, ``lag`` (2,) the
        joints' position minus the command, ``pos`` (2,) the joints' x, y, ``early``: the next
        segment's expected contacts and their felt forces (a contact may come a little early).
        Returns (command offset increment (2,), pause the trajectory, stop)."""
        s = self.s
        self.over_s = self.over_s + dt if total_n > s.force_limit_n else 0.0
        if self.over_s >= s.force_limit_s:
            self.log(t, "force over limit", cur, seen, "stop", force_n=round(float(total_n), 3))
            return np.zeros(2), True, True
        self.pos = np.zeros(2) if pos is None else np.asarray(pos, float)
        if self.recovery is not None:
            return self._recover(t, dt, cur, felt, unexpected, seen, goal_expected)
        touch = s.touch_force_n
        step = np.zeros(2)
        pairs = list(zip(cur, felt, strict=True)) + list(zip(*early, strict=True))
        for e, f in pairs:  # felt early: the world is offset along the normal
            if f > touch and e.gap > s.gap_tol_m:
                step += e.normal * e.gap
                key = (e.label(), round(e.gap / s.gap_tol_m))
                if key not in self.localized:
                    self.localized.add(key)
                    self.log(t, "expected contact before its predicted place", [e], seen,
                             "localize: command offset moved along the contact normal",
                             gap_m=round(e.gap, 6))
        self.unexpected_s = self.unexpected_s + dt if unexpected else 0.0
        if self.unexpected_s >= s.grace_s:
            unfelt = [e for e, f in zip(cur, felt, strict=True) if f <= touch]
            if unfelt:  # the model says where the part should be touching: go there
                self.unexpected_s = 0.0
                return self._start_seek(t, unfelt, unexpected, "unexpected contact", silent=False)
            return self._start_slide(t, cur, unexpected, seen, centre, lag)
        missing = [e for e, f in zip(cur, felt, strict=True) if f <= touch and e.gap < -s.gap_tol_m]
        self.missing_s = self.missing_s + dt if missing else 0.0
        if self.missing_s >= s.grace_s:
            return self._start_seek(t, missing, seen, "expected contact missing", silent=False)
        if at_end and not self.seated:
            exp, f_goal = goal_expected
            absent = [e for e, f in zip(exp, f_goal, strict=True) if f <= touch]
            self.seated = True
            if absent:
                return self._start_seek(t, absent, seen, "goal contact not felt", silent=True)
        return step, False, False

    # --- recoveries -----------------------------------------------------------------------
    def _count(self, t, cur, seen):
        self.recoveries += 1
        if self.recoveries > self.s.max_recoveries:
            self.log(t, "too many recoveries", cur, seen, "stop", recoveries=self.recoveries - 1)
            return False
        return True

    def _start_seek(self, t, missing, seen, deviation, silent):
        d = -np.sum([e.normal for e in missing], axis=0)
        d = d / max(np.hypot(*d), 1e-12)
        self.recovery = Recovery(SEEK, d, targets=tuple(e.label() for e in missing), started=t, silent=silent)
        self.missing_s = 0.0
        if not silent:
            if not self._count(t, missing, seen):
                self.recovery = None
                return np.zeros(2), True, True
            self.log(t, deviation, missing, seen, "recover: move along the expected contacts' normals until made")
        return np.zeros(2), True, False

    def _start_slide(self, t, cur, unexpected, seen, centre, lag):
        f = np.array([row[3] for row in unexpected])
        n = np.sum([row[2] * row[3] for row in unexpected], axis=0) / f.sum()
        n = n / max(np.hypot(*n), 1e-12)
        p = np.sum([row[1] * row[3] for row in unexpected], axis=0) / f.sum()
        tan = np.array([-n[1], n[0]])
        self.face_pos = self.pos.copy()
        side = float(np.dot(tan, centre - p))
        self.unexpected_s = 0.0
        if not self._count(t, cur, seen):
            return np.zeros(2), True, True
        if abs(side) < 1e-4:  # a face on a face: no side to slide to; back off along the normal
            self.recovery = Recovery(SLIDE, n, normal=n, started=t)
            self.log(t, "unexpected contact", cur, unexpected, "recover: back off along its normal")
        else:
            self.recovery = Recovery(SLIDE, tan * np.sign(side), normal=n, started=t)
            self.log(t, "unexpected contact", cur, unexpected,
                     "recover: slide along its face toward the part's centre until it is gone")
        # the command went on into the face before the contact was felt: bring it back to the part
        lift = 0.0 if lag is None else max(float(np.dot(lag, n)), 0.0)
        self.recovery.pressed = lift
        return n * lift, True, False

    def _recover(self, t, dt, cur, felt, unexpected, seen, goal_expected):
        s, r = self.s, self.recovery
        v = s.seek_speed_m_s * dt
        if r.kind == SEEK:
            exp, f_goal = goal_expected if r.silent else (cur, felt)
            made = [e for e, f in zip(exp, f_goal, strict=True) if f > s.touch_force_n and e.label() in r.targets]
            if made or unexpected:
                self.recovery = None
                if not r.silent or r.travelled > s.gap_tol_m:
                    if r.silent:  # the goal seat had to go farther than the tolerance: a deviation
                        self.log(t, "goal contact missing at its predicted place", exp, seen,
                                 "recover: moved along the contacts' normals until made",
                                 travelled_m=round(r.travelled, 6))
                    self.log(t, "recovered", made, seen, "continue", travelled_m=round(r.travelled, 6),
                             recovery=r.kind)
                return -r.direction * min(self.retract_m, r.travelled), False, False
        else:
            against = sum(row[3] for row in unexpected if float(np.dot(row[2], r.direction)) < -0.5)
            if against > 2 * s.press_force_n and not np.allclose(r.direction, r.normal):
                # a face across the slide stops it: the part is over the opening, go on down
                self.recovery = None
                self.log(t, "recovered", cur, seen, "continue (slide blocked by a face across it)",
                         travelled_m=round(r.travelled, 6), recovery=r.kind)
                return -r.normal * r.pressed, False, False
            dropped = float(np.dot(self.face_pos - self.pos, r.normal)) >= s.drop_m
            if not unexpected and (dropped or np.allclose(r.direction, r.normal)):
                r.clear_s += dt  # gone, and the part moved past the face: the slide is done
                if r.clear_s >= s.clear_s:
                    self.recovery = None
                    self.log(t, "recovered", cur, seen, "continue", travelled_m=round(r.travelled, 6),
                             recovery=r.kind)
                    # the lift and the pressing were no estimate of the world's offset: undo them
                    return -r.normal * r.pressed, False, False
            else:
                r.clear_s = 0.0
        if r.travelled + v > s.max_search_m:
            self.recovery = None
            what = (f"{', '.join(r.targets)} not made" if r.kind == SEEK else "unexpected contact not cleared")
            self.log(t, f"recovery failed: {what} within {s.max_search_m * 1e3:.1f} mm", cur, seen, "stop",
                     travelled_m=round(r.travelled, 6), recovery=r.kind)
            return np.zeros(2), True, True
        r.travelled += v
        step = r.direction * v
        if r.kind == SLIDE and not np.allclose(r.direction, r.normal):
            f = sum(row[3] for row in unexpected)  # keep pressing lightly on the face while sliding
            err = min(max(f - s.press_force_n, -2.0), 2.0)
            r.pressed += s.admittance_m_s_n * err * dt
            step = step + r.normal * (s.admittance_m_s_n * err * dt)
        return step, True, False
