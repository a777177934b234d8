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
from apo_execution.contact_geom import standoff_path
from apo_execution.hybrid import HybridController
from apo_execution.sim import JOINT_NAMES, GantrySim
from apo_execution.validate import validate

CONTACT_FORCE_EPS_N = 1e-6  # a step with more total normal force than this is "in contact"


class Execution:
    """One run of a path: validation at construction, then ``advance`` until ``done``."""

    def __init__(self, scene, path, config=None, goal=None, frame_times=0, table=None):
        config = config or ExecConfig()
        self.scene, self.path, self.cfg = scene, path, config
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
        if self.done:
            return
        self.sim = GantrySim(scene, config.limits, config.sim, start=self.traj.q[0])
        self.dt = self.sim.dt
        self.end_time = self.traj.duration + config.tol.settle_s
        self.hold_q = None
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

    def _step(self):
        sim, tol = self.sim, self.cfg.tol
        t = sim.time
        if self.hold_q is not None:
            q_ref, qd_ref, k = self.hold_q, np.zeros(3), None
        elif self._next[0] == t:
            q_ref, qd_ref, k = self._next[1]
        else:
            q_ref, qd_ref, k = self.traj.sample(t)
        seg = int(self.path.segment_of[self.traj.index[k]]) if k is not None else -1
        contacts = self.path.segments[seg].contacts if seg >= 0 and self.hold_q is None else ()
        if self.hybrid is not None and contacts:
            q, qd = sim.state()
            sim.force_xy(self.hybrid.force(contacts, q_ref, qd_ref, q, qd), q_ref[2], qd_ref[2])
        else:  # free space (and holding): position control, which tracks tighter than the impedance
            sim.command(q_ref, qd_ref)
        if self.frame_times and t >= self.frame_times[0]:
            self.frame_times.pop(0)
            self.frames.append((t, self.render()))
        sim.step()
        pose = sim.peg_pose()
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
            self._next = (sim.time, self.traj.sample(sim.time))  # also the next step's reference
            q_now = self._next[1][0]
        e = q_now - pose  # tracking error against the reference at the time of the reading
        ep, eth = math.hypot(e[0], e[1]), abs(e[2])
        if self.hold_q is None:
            self.err_max, self.err_th_max = max(self.err_max, ep), max(self.err_th_max, eth)
            self.err_sq += ep * ep
            if ep > tol.jam_error_m or eth > tol.jam_theta_rad:
                self.stuck_s += self.dt
                if self.stuck_s >= tol.jam_time_s:
                    self.jammed = True
                    self.stop()
            else:
                self.stuck_s = 0.0
        if self.steps % self.record_every == 0:
            q, qd = sim.state()
            self.rec_t.append(sim.time)
            self.rec_q.append(q)
            self.rec_qd.append(qd)
            self.rec_cmd.append(q_ref)
            self.rec_f.append(force)
        if sim.time >= self.end_time - 1e-12:
            self.done = True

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
        if self.refusal is not None:
            base.update({"success": False, "final": None, "final_error": None, "peak_contact_force_n": 0.0,
                         "mean_contact_force_n": 0.0, "jammed": False, "stopped": False, "duration_s": 0.0,
                         "moved": False})
            return base
        final = self.sim.peg_pose()
        dp = float(np.hypot(*(final[:2] - self.goal[:2])))
        dth = float(abs(final[2] - self.goal[2]))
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


def execute(scene, path, config=None, goal=None, frame_times=0):
    """Validate and run path to the end; returns (result dict, frames [(t, rgb)])."""
    ex = Execution(scene, path, config, goal=goal, frame_times=frame_times)
    try:
        if not ex.done:
            ex.run()
            if frame_times:
                ex.frames.append((ex.sim.time, ex.render()))
        return ex.result(), ex.frames
    finally:
        ex.close()
