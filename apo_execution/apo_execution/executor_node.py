"""``executor`` node: validates the modeled path and runs it on the simulated gantry.

Subscribes ``scene`` (or parameter ``scene_file``), ``model/json`` (segments, for the hybrid
mode) and ``model/path`` (latched; each new path is one execution request); offers the service
``~/stop`` (std_srvs/Trigger: halt the running execution where it is). Parameters ``world_dx_m``,
``world_dy_m``, ``world_dtheta_rad``, ``grasp_rotate_rad`` move the simulated world only (the
executor still plans with the scene); ``monitor`` turns on execution monitoring, whose events go
to ``executor/monitor``. Publishes ``gantry/joint_states`` while the gantry moves and once when it
comes to rest, the commanded ``gantry/joint_trajectory`` once a path is accepted, and
``executor/status`` (latched): waiting, refused (with the reason; the robot does not move),
executing, stopped, done (the execution result of formats.md). The simulation advances on a steady
timer, ``real_time_factor`` times faster than the wall, that runs only during an execution (the
idle node sleeps).
"""

import numpy as np

from apo_contacts.errors import InputError
from apo_contacts.features import FeatureTable
from apo_contacts.scene import load_scene
from apo_execution.config import ExecConfig, MonitorSettings, Tolerances
from apo_execution.execute import Execution
from apo_execution.modelio import model_from_json, path_from_poses
from apo_execution.sim import JOINT_NAMES
from apo_execution.world import Displacement

RESULT_SKIP = ("joint_states",)  # bulky result fields left out of the status message


def make_node():
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node
    from std_srvs.srv import Trigger

    from apo_msgs_py import convert as cv
    from apo_msgs_py import topics
    from apo_msgs_py.node_util import changed_scene, declare, publisher, subscribe

    class Executor(Node):
        def __init__(self):
            super().__init__("executor")
            self.scene_file = declare(self, "scene_file", "", "scene JSON file; empty: take the `scene` topic")
            mode = declare(self, "mode", "position", "control mode: position or hybrid (force references)")
            speed = declare(self, "speed_scale", 1.0, "fraction of the joint velocity limits to use, (0, 1]")
            self.rate_hz = declare(self, "state_rate_hz", 50.0, "joint state / control block rate [Hz]")
            self.rtf = declare(self, "real_time_factor", 1.0, "simulated seconds per wall second")
            pos_tol = declare(self, "goal_tolerance_m", Tolerances.goal_position_m, "success: position error [m]")
            th_tol = declare(self, "goal_tolerance_rad", Tolerances.goal_theta_rad, "success: angle error [rad]")
            pen = declare(self, "max_penetration_m", Tolerances.max_penetration_m,
                          "validation: deepest allowed overlap of a path sample with a fixed part [m]")
            standoff = declare(self, "contact_standoff_m", ExecConfig.contact_standoff_m,
                               "command samples in contact this far off the modeled surfaces [m]")
            partial = declare(self, "allow_partial", False,
                              "run a model that covers only part of its demonstration (its coverage says so)")
            world = Displacement(declare(self, "world_dx_m", 0.0, "simulated fixed parts moved along x [m]"),
                                 declare(self, "world_dy_m", 0.0, "simulated fixed parts moved along y [m]"),
                                 declare(self, "world_dtheta_rad", 0.0,
                                         "simulated fixed parts turned about the world origin [rad]"),
                                 grasp_rad=declare(self, "grasp_rotate_rad", 0.0,
                                                   "simulated part held turned in the gripper [rad]"))
            monitor = declare(self, "monitor", False, "monitor the sensed contact state; recover or stop")
            if mode not in ("position", "hybrid"):
                raise InputError("parameters", "mode", f"{mode!r} is not position or hybrid")
            if not np.all(np.isfinite([world.dx, world.dy, world.dtheta, world.grasp_rad])):
                raise InputError("parameters", "world_*", "the simulated world's displacement must be finite")
            if not 0 < speed <= 1 or self.rate_hz <= 0 or self.rtf <= 0 or min(pos_tol, th_tol, pen) <= 0 \
                    or not 0 <= standoff < 1e-3:
                raise InputError("parameters", None, "speed_scale in (0, 1]; rates, factor, tolerances > 0; "
                                 "contact_standoff_m in [0, 0.001)")
            tol = Tolerances(goal_position_m=pos_tol, goal_theta_rad=th_tol, max_penetration_m=pen)
            self.cfg = ExecConfig(mode=mode, speed_scale=speed, tol=tol, contact_standoff_m=standoff,
                                  allow_partial=bool(partial), monitor=MonitorSettings(enabled=monitor))
            self.world = world
            self.events_sent = 0
            self.scene = self.table = self.execution = None
            self.model_json = None
            self.pending_path = None
            self.pub_state = publisher(self, topics.GANTRY_JOINT_STATES)
            self.pub_traj = publisher(self, topics.GANTRY_TRAJECTORY)
            self.pub_status = publisher(self, topics.EXECUTOR_STATUS)
            self.pub_monitor = publisher(self, topics.EXECUTOR_MONITOR)
            self.subs = [subscribe(self, topics.MODEL_JSON, self.on_model_json),
                         subscribe(self, topics.MODEL_PATH, self.on_path)]
            self.srv_stop = self.create_service(Trigger, "~/stop", self.on_stop)
            if self.scene_file:
                self.set_scene(load_scene(self.scene_file))
            else:
                self.subs.append(subscribe(self, topics.SCENE, self.on_scene))
            self.status("waiting", {"reason": "" if self.scene else "waiting for a scene"})
            self.timer = self.create_timer(1.0 / self.rate_hz, self.on_timer,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
            self.timer.cancel()  # started by an accepted path, cancelled once the gantry is at rest

        # --- inputs ---------------------------------------------------------------------
        def set_scene(self, scene):
            self.scene, self.table = scene, FeatureTable(scene)
            self.get_logger().info(f"scene {scene.name!r}")
            if self.pending_path is not None:
                msg, self.pending_path = self.pending_path, None
                self.on_path(msg)

        def on_scene(self, msg):
            scene = changed_scene(self, msg, self.scene)
            if scene is not None:
                self.set_scene(scene)

        def on_model_json(self, msg):
            try:
                self.model_json = cv.json_from_msg(msg)
            except cv.MappingError as e:
                self.get_logger().error(f"bad model on `model/json`: {e}")

        def on_path(self, msg):
            if self.scene is None:
                self.pending_path = msg
                return
            if self.execution is not None and not self.execution.done:
                self.refuse("model/path", "busy: an execution is running (call the executor/stop service first)")
                return
            rows = cv.path_from_msg(msg)
            try:
                path = self.exec_path(rows)
            except InputError as e:
                self.refuse(e.where or "model/path", e.problem)
                return
            self.start(path)

        def exec_path(self, rows):
            """ExecPath of a received path; segments from model/json when it is the same path."""
            if len(rows) < 2:
                raise InputError("topic model/path", "poses", "needs at least 2 poses")
            m = self.model_json
            if isinstance(m, dict) and isinstance(m.get("path"), list) and len(m["path"]) == len(rows):
                mine = np.asarray(m["path"], float)
                if mine.shape == rows.shape and np.allclose(mine[:, :3], rows[:, :3], atol=1e-7):
                    return model_from_json({**m, "path": rows.tolist()}, "topic model/json", self.table,
                                           self.scene.name)
            return path_from_poses(rows[:, 0], rows[:, 1:], "topic model/path")

        def on_stop(self, _request, response):
            if self.execution is not None and not self.execution.done:
                self.execution.stop()
                self.get_logger().warning("stop requested: holding position")
                response.success, response.message = True, "stopping: holding position"
            else:
                response.success, response.message = False, "no execution is running"
            return response

        # --- execution ------------------------------------------------------------------
        def start(self, path):
            old = self.execution
            ex = Execution(self.scene, path, self.cfg, table=self.table, world=self.world)
            self.events_sent = 0
            if ex.refusal is not None:
                ex.close()
                self.refuse(ex.refusal.where, ex.refusal.reason)  # the previous gantry keeps holding
                return
            if old is not None:
                old.close()
            self.execution = ex
            tr = ex.traj
            self.pub_traj.publish(cv.trajectory_to_msg(tr.t, tr.q, stamp=self.now_s(),
                                                       joint_names=JOINT_NAMES))
            self.status("executing", {"trajectory_duration_s": tr.duration, "waypoints": len(tr.t)})
            self.timer.reset()
            self.get_logger().info(f"executing {len(tr.t)} waypoints over {tr.duration:.2f} s ({self.cfg.mode})")

        def refuse(self, where, reason):
            text = f"{where}: {reason}"
            self.get_logger().error(f"path refused, robot not moved: {text}")
            self.status("refused", {"refused": True, "success": False, "reason": text})

        def on_timer(self):
            ex = self.execution
            if ex is None or ex.sim is None:
                return
            if not ex.done:
                steps = max(1, int(round(self.rtf / (self.rate_hz * ex.dt))))
                done = ex.advance(steps)
                self.publish_events(ex)
                if done:
                    self.finish(ex)
            q, qd = ex.sim.state()
            self.pub_state.publish(cv.joint_state_to_msg(self.now_s(), q, qd, joint_names=JOINT_NAMES))
            if ex.done:
                self.timer.cancel()  # at rest: nothing changes until the next path

        def publish_events(self, ex):
            events = ex.monitor.events if ex.monitor is not None else ()
            for ev in events[self.events_sent:]:
                self.pub_monitor.publish(cv.monitor_event_to_msg(self.now_s(), ev))
                self.get_logger().warning(f"monitor: {ev['deviation']}: {ev['action']}")
            self.events_sent = len(events)

        def finish(self, ex):
            res = {k: v for k, v in ex.result().items() if k not in RESULT_SKIP}
            state = "stopped" if res.get("stopped") else "done"
            self.status(state, res)
            e = res["final_error"]
            self.get_logger().info(f"{state}: success={res['success']} jammed={res['jammed']} final error "
                                   f"{1e3 * e['position_m']:.3f} mm, peak force {res['peak_contact_force_n']:.2f} N")

        def halt(self):
            """Shutdown: stop any motion where it is (no further steps are taken)."""
            if self.execution is not None and not self.execution.done:
                self.execution.stop()

        def status(self, state, fields):
            self.pub_status.publish(cv.execution_status_to_msg(self.now_s(), state, fields))

        def now_s(self):
            return self.get_clock().now().nanoseconds * 1e-9

        def destroy_node(self):
            self.halt()
            if self.execution is not None:
                self.execution.close()
            return super().destroy_node()

    return Executor()


def main(args=None):
    from apo_msgs_py.node_util import run

    return run(make_node, args)


if __name__ == "__main__":
    raise SystemExit(main())
