"""Run a validated path on the simulated gantry and measure the outcome (no ROS).

``Execution`` is stepped in blocks (``advance``) so a node can publish state and honour a
stop between blocks; ``execute`` runs one to the end and returns the result dict (the
execution-result format of formats.md plus extra fields).
"""

import math
import time
from dataclasses import replace

import numpy as np

from apo_contacts.features import FeatureTable
from apo_execution.config import ExecConfig
from apo_execution.contact_geom import distance_rows, standoff_path
from apo_execution.hybrid import HybridController
from apo_execution.monitor import Monitor
from apo_execution.sensing import expected_contacts, felt_forces, match
from apo_execution.sim import JOINT_NAMES, GantrySim
from apo_execution.validate import validate
from apo_execution.world import Displacement

CONTACT_FORCE_EPS_N = 1e-6  # a step with more total normal force than this is "in contact"


class Execution:
    """One run of a path: validation at construction, then ``advance`` until ``done``.

    ``world``: the simulated world's Displacement from the scene (world.py); the executor
    never sees it: it validates, plans and monitors with ``scene`` and the sensed contacts.
    """

    def __init__(self, scene, path, config=None, goal=None, frame_times=0, table=None, world=None):
        config = config or ExecConfig()
        self.scene, self.path, self.cfg = scene, path, config
        self.world = world or Displacement()
        self.table = table or FeatureTable(scene)
        self.goal = np.asarray(path.goal if goal is None else goal, dtype=float)
        self.wall0 = time.perf_counter()
        self.traj, self.refusal = validate(scene, path, config, self.table)
        if self.refusal is None and config.contact_standoff_m > 0 and path.segments:
            # the model's contact samples lie exactly on the surfaces: command them a hair off
            # (a wall flush with a hole's edge otherwise catches the peg on the slightest error;
            # in hybrid mode the normal force then closes the standoff where a contact is there)
            shifted = replace(path, samples=np.column_stack([path.samples[:, 0],
                                                             standoff_path(self.table, path, config.contact_standoff_m)]))
            self.traj, self.refusal = validate(scene, shifted, config, self.table)
        self.sim = None
        self.done = self.refusal is not None
        self.stopped = self.jammed = False
        self.frames, self.frame_times = [], []
        self.monitor = None
        if config.monitor.enabled:
            self.monitor = Monitor(config.monitor, config.contact_standoff_m if config.mode == "position" else 0.0)
        self.frame_events = []  # monitor events shown on each frame
        if self.done:
            return
        self.sim = GantrySim(self.world.scene(scene), config.limits, config.sim, start=self.traj.q[0],
                             grasp_rad=self.world.grasp_rad)
        self.dt = self.sim.dt
        self.end_time = self.traj.duration + config.tol.settle_s
        self.hold_q = None
        self.tau = 0.0  # the trajectory's clock: stands still while a recovery runs
        self.delta = np.zeros(3)  # command offset: the executor's estimate of the world's offset
        self.paused = False
        self.rate = 1.0  # the trajectory clock's rate (guarded approach)
        self.sense_every = max(1, int(round(config.monitor.sense_period_s / self.dt)))
        self.sense_dt = self.sense_every * self.dt
        self._next = (None, None)
        self.stuck_s = 0.0
        n_seg = max(len(path.segments), 1)
        self.seg_peak = np.zeros(n_seg)
        self.seg_sum = np.zeros(n_seg)
        self.seg_steps = np.zeros(n_seg, dtype=int)
        self.peak_force = self.force_sum = 0.0
        self.contact_steps = self.steps = 0
        self.max_pen = 0.0
        self.err_max = self.err_th_max = self.err_sq = 0.0
        self.record_every = max(1, int(round(1.0 / (config.record_rate_hz * self.dt))))
        self.rec_t, self.rec_q, self.rec_qd, self.rec_cmd, self.rec_f = [], [], [], [], []
        if frame_times:
            self.frame_times = list(np.linspace(0.0, self.end_time, int(frame_times)))
        self.m_centre = scene.moving.polygon.mean(axis=0)
        self.hybrid = None
        if config.mode == "hybrid":
            s = config.sim
            inertia = s.link_inertia_kg_m2 + s.peg_mass_kg * self.table.m_radius**2 / 3
            masses = (3 * s.link_mass_kg + s.peg_mass_kg, 2 * s.link_mass_kg + s.peg_mass_kg, inertia)
            self.hybrid = HybridController(self.table, config.hybrid, masses)
        elif config.mode != "position":
            raise ValueError(f"unknown mode {config.mode!r}")

    # --- running ------------------------------------------------------------------------
    def stop(self):
        """Halt now: hold the current position until the end (the node's stop / shutdown)."""
        if not self.done and not self.stopped:
            self.stopped = True
            self.hold_q = self.sim.state()[0]
            self.end_time = min(self.end_time, self.sim.time + self.cfg.tol.settle_s)

    def advance(self, n_steps):
        """Run up to n_steps control steps; returns True when finished."""
        for _ in range(n_steps):
            if self.done:
                break
            self._step()
        return self.done

    def run(self):
        while not self.advance(1000):
            pass
        return self.result()

    def _reference(self):
        if self._next[0] == self.tau:
            return self._next[1]
        return self.traj.sample(self.tau)

    def _sense(self, seg, contacts):
        """Sensed contacts against the expected ones: the hybrid mode's following and the monitor."""
        sim, mcfg, segs = self.sim, self.cfg.monitor, self.path.segments
        q = sim.state()[0]
        qb = q - self.delta  # where the executor believes the part is, in the model's scene
        seen = sim.contacts()
        nxt_set = (segs[seg + 1].contacts if seg + 1 < len(segs) else frozenset()) - set(contacts)
        prv_set = (segs[seg - 1].contacts if seg >= 1 else frozenset()) - set(contacts) - nxt_set
        cur = expected_contacts(self.table, contacts, qb)
        nxt = expected_contacts(self.table, nxt_set, qb)
        around = cur + nxt + expected_contacts(self.table, prv_set, qb)
        idx = match(around, seen, math.radians(mcfg.normal_match_deg))
        felt_all, unexpected = felt_forces(around, seen, idx, mcfg.touch_force_n)
        felt, felt_nxt = felt_all[:len(cur)], felt_all[len(cur):len(cur) + len(nxt)]
        self._align(cur, seen, idx)
        if self.hybrid is not None and (cur or nxt):
            # the current contacts are sought and kept at the reference force; the next segment's,
            # where they already press, are only backed off from (they come a little early)
            push = np.maximum(felt_nxt, self.cfg.hybrid.normal_force_n)
            self.delta[:2] += self.hybrid.follow(cur + nxt, np.concatenate([felt, push]), self.sense_dt)
            r = np.hypot(*self.delta[:2])
            if r > self.cfg.hybrid.max_follow_m:
                self.delta[:2] *= self.cfg.hybrid.max_follow_m / r
        if self.monitor is None:
            return
        # guarded approach: near the surfaces of this segment's and the next one's contacts that
        # are not felt yet, the path runs at most guard_speed (an impact at full speed is a force
        # spike in any mode)
        touched = {e.contact for e, f in zip(cur + nxt, felt_all, strict=False) if f > mcfg.touch_force_n}
        rows = distance_rows(self.table, (set(contacts) | nxt_set) - touched, qb)[0]
        self.rate = 1.0
        if len(rows) and np.min(np.abs(rows)) < mcfg.guard_m:
            v = float(np.hypot(*self._reference()[1][:2]))
            self.rate = min(1.0, mcfg.guard_speed_m_s / v) if v > 0 else 1.0
        at_end = self.tau >= self.traj.duration
        goal = ([], [])
        if at_end and segs:
            g = expected_contacts(self.table, segs[-1].contacts, qb)
            gi = match(g, seen, math.radians(mcfg.normal_match_deg))
            goal = (g, felt_forces(g, seen, gi, mcfg.touch_force_n)[0])
        c, sn = math.cos(q[2]), math.sin(q[2])
        centre = q[:2] + np.array([c * self.m_centre[0] - sn * self.m_centre[1], sn * self.m_centre[0] + c * self.m_centre[1]])
        total = float(sum(row[3] for row in seen))
        lag = (q - (self._reference()[0] + self.delta))[:2]
        inc, self.paused, halt = self.monitor.step(sim.time, self.sense_dt, cur, felt, unexpected, seen, total, centre,
                                                   at_end, goal, lag, q[:2], early=(nxt, felt_nxt))
        self.delta[:2] += inc
        if halt:
            self.stop()

    def _align(self, cur, seen, idx):
        """Turn the part with the fixtures: a felt contact on a fixed edge (ve, ee) whose sensed
        normal is turned from the model's says the fixture is turned by that angle."""
        hs, touch = self.cfg.hybrid, self.cfg.monitor.touch_force_n
        ang, w = 0.0, 0.0
        for row, k in zip(seen, idx, strict=True):
            if 0 <= k < len(cur) and cur[k].contact.kind in ("ve", "ee") and row[3] > touch:
                e, n = cur[k].normal, row[2]
                ang += row[3] * math.atan2(e[0] * n[1] - e[1] * n[0], float(np.dot(e, n)))
                w += row[3]
        if w > 0 and hs.align_gain > 0:
            phi = min(max(ang / w, -hs.max_align_rad), hs.max_align_rad)
            self.delta[2] += hs.align_gain * (phi - self.delta[2])

    def _step(self):
        sim, tol = self.sim, self.cfg.tol
        t = sim.time
        if self.hold_q is not None:
            q_ref, qd_ref, k = self.hold_q, np.zeros(3), None
        else:
            q_ref, qd_ref, k = self._reference()
        seg = int(self.path.segment_of[self.traj.index[k]]) if k is not None else -1
        contacts = self.path.segments[seg].contacts if seg >= 0 and self.hold_q is None else ()
        if self.hold_q is None and (self.monitor is not None or (self.hybrid is not None and contacts)) \
                and self.steps % self.sense_every == 0:
            self._sense(seg, contacts)
        if self.hold_q is not None:
            q_cmd, qd_ref = self.hold_q, np.zeros(3)
        else:
            q_cmd = q_ref + self.delta
            qd_ref = qd_ref * (0.0 if self.paused else self.rate)
        if self.hybrid is not None and contacts and self.hold_q is None:
            q, qd = sim.state()
            sim.force_xy(self.hybrid.force(contacts, q_cmd, qd_ref, q, qd, q_model=q_ref), q_cmd[2], qd_ref[2])
        else:  # free space (and holding): position control, which tracks tighter than the impedance
            sim.command(q_cmd, qd_ref)
        if self.frame_times and t >= self.frame_times[0]:
            self.frame_times.pop(0)
            self.frames.append((t, self.render()))
            self.frame_events.append(len(self.monitor.events) if self.monitor else 0)
        sim.step()
        if self.hold_q is None:
            rate = 0.0 if self.paused else self.rate
            self.tau += self.dt * rate
            self.end_time += self.dt * (1.0 - rate)  # the path's remaining time waits for recoveries
        force, _, pen = sim.contact_force()
        self.steps += 1
        self.max_pen = max(self.max_pen, pen)
        if force > CONTACT_FORCE_EPS_N:
            self.contact_steps += 1
            self.force_sum += force
        self.peak_force = max(self.peak_force, force)
        s = max(seg, 0)
        self.seg_peak[s] = max(self.seg_peak[s], force)
        self.seg_sum[s] += force
        self.seg_steps[s] += 1
        if self.hold_q is not None:
            q_now = self.hold_q
        else:
            self._next = (self.tau, self.traj.sample(self.tau))  # also the next step's reference
            q_now = self._next[1][0] + self.delta
        e = q_now - sim.state()[0]  # tracking error of the joints against the command
        ep, eth = math.hypot(e[0], e[1]), abs(e[2])
        if self.hold_q is None:
            self.err_max, self.err_th_max = max(self.err_max, ep), max(self.err_th_max, eth)
            self.err_sq += ep * ep
            if ep > tol.jam_error_m or eth > tol.jam_theta_rad:
                self.stuck_s += self.dt
                if self.stuck_s >= tol.jam_time_s:
                    self.jammed = True
                    if self.monitor is not None:
                        self.monitor.log(sim.time, f"stuck: tracking error {1e3 * ep:.2f} mm, {eth:.3f} rad for "
                                         f"{tol.jam_time_s:.2f} s", [], sim.contacts(), "stop")
                    self.stop()
            else:
                self.stuck_s = 0.0
        if self.steps % self.record_every == 0:
            q, qd = sim.state()
            self.rec_t.append(sim.time)
            self.rec_q.append(q)
            self.rec_qd.append(qd)
            self.rec_cmd.append(q_cmd)
            self.rec_f.append(force)
        if sim.time >= self.end_time - 1e-12:
            self.done = True
            self._final_check()

    def _final_check(self):
        """Monitoring: a run that ends away from the goal it believes in ends stopped, with an event."""
        if self.monitor is None or self.stopped:
            return
        q = self.sim.state()[0] - self.delta
        dp, dth = math.hypot(*(q[:2] - self.goal[:2])), abs(q[2] - self.goal[2])
        tol = self.cfg.tol
        if dp > tol.goal_position_m or dth > tol.goal_theta_rad:
            self.monitor.log(self.sim.time, f"goal not reached: {1e3 * dp:.2f} mm, {dth:.3f} rad from the "
                             "modeled goal (offset estimate applied)", [], self.sim.contacts(), "stop")
            self.stopped = True

    def render(self, width=320, height=240):
        """RGB image (h, w, 3) of the current state (TinyRenderer, oblique view from above)."""
        from apo_execution.render import render_rgb

        return render_rgb(self.sim, width, height)

    # --- result -------------------------------------------------------------------------
    def result(self):
        """The execution-result dict of formats.md (+ extra fields)."""
        goal = [float(v) for v in self.goal]
        base = {"goal": goal, "refused": self.refusal is not None, "reason": str(self.refusal or ""),
                "mode": self.cfg.mode}
        if not self.world.is_identity:
            base["world"] = {**self.world.to_json(), "goal": [float(v) for v in self.world.apply(self.goal)]}
        if self.monitor is not None:
            base["monitor"] = list(self.monitor.events)
        if self.refusal is not None:
            base.update({"success": False, "final": None, "final_error": None, "peak_contact_force_n": 0.0,
                         "mean_contact_force_n": 0.0, "jammed": False, "stopped": False, "duration_s": 0.0,
                         "moved": False})
            return base
        final = self.sim.peg_pose()
        goal_w = self.world.apply(self.goal)  # success is judged in the simulated world
        dp = float(np.hypot(*(final[:2] - goal_w[:2])))
        dth = float(abs(final[2] - goal_w[2]))
        tol = self.cfg.tol
        ok = dp <= tol.goal_position_m and dth <= tol.goal_theta_rad and not self.jammed and not self.stopped
        n_track = max(self.steps, 1)
        segs = []
        for k, s in enumerate(self.path.segments):
            segs.append({"segment": k, "contacts": [c.to_json() for c in sorted(s.contacts)],
                         "peak_contact_force_n": float(self.seg_peak[k]),
                         "mean_contact_force_n": float(self.seg_sum[k] / max(self.seg_steps[k], 1)),
                         "steps": int(self.seg_steps[k])})
        base.update({
            "success": bool(ok), "final": [float(v) for v in final],
            "final_error": {"position_m": dp, "theta_rad": dth},
            "peak_contact_force_n": float(self.peak_force),
            "mean_contact_force_n": float(self.force_sum / max(self.contact_steps, 1)),
            "jammed": bool(self.jammed), "stopped": bool(self.stopped and not self.jammed),
            "duration_s": float(self.sim.time), "trajectory_duration_s": self.traj.duration,
            "moved": True,
            "tracking_error": {"max_position_m": self.err_max, "rms_position_m": math.sqrt(self.err_sq / n_track),
                               "max_theta_rad": self.err_th_max},
            "max_penetration_m": float(self.max_pen),
            "offset_estimate_m": [float(v) for v in self.delta[:2]],
            "segments": segs,
            "tolerances": {"goal_position_m": tol.goal_position_m, "goal_theta_rad": tol.goal_theta_rad},
            "sim": {"time_step_s": self.cfg.sim.time_step_s, "steps": self.steps,
                    "wall_time_s": time.perf_counter() - self.wall0},
            "joint_states": {"name": list(JOINT_NAMES), "t": [round(t, 6) for t in self.rec_t],
                             "position": np.round(np.array(self.rec_q), 7).tolist(),
                             "velocity": np.round(np.array(self.rec_qd), 6).tolist(),
                             "commanded": np.round(np.array(self.rec_cmd), 7).tolist(),
                             "contact_force_n": np.round(np.array(self.rec_f), 4).tolist()},
        })
        return base

    def close(self):
        if self.sim is not None:
            self.sim.close()


def execute(scene, path, config=None, goal=None, frame_times=0, world=None):
    """Validate and run path to the end (in ``world``, a Displacement of the scene's fixed parts
    that only the simulator sees); returns (result dict, frames [(t, rgb)])."""
    ex = Execution(scene, path, config, goal=goal, frame_times=frame_times, world=world)
    try:
        if not ex.done:
            ex.run()
            if frame_times:
                ex.frames.append((ex.sim.time, ex.render()))
                ex.frame_events.append(len(ex.monitor.events) if ex.monitor else 0)
        return ex.result(), ex.frames
    finally:
        ex.close()
