"""Start nodes as separate processes (like ``ros2 launch``): prefixed logs, clean stop, loud deaths.

Each process gets its own session, so a terminal's Ctrl-C reaches only the launcher, which
forwards SIGINT to every child, waits, then escalates to SIGTERM and SIGKILL.
"""

import importlib.util
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

STOP_WAIT_S = 5.0
DISCOVERY_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")  # rmw's values (Jazzy)


def confine_discovery(requested=None):
    """Set this process's DDS discovery range, which the nodes it starts inherit: ``requested``,
    else ``$ROS_AUTOMATIC_DISCOVERY_RANGE``, else LOCALHOST (no discovery traffic off the machine).
    Returns (range, where it came from); an unknown value is a ValueError naming it."""
    if requested:
        value, source = requested.upper(), "--discovery-range"
    elif os.environ.get(DISCOVERY_ENV):
        value, source = os.environ[DISCOVERY_ENV].upper(), DISCOVERY_ENV
    else:
        value, source = "LOCALHOST", "default"
    if value not in DISCOVERY_RANGES:
        raise ValueError(f"{value!r} is not one of {', '.join(DISCOVERY_RANGES)}")
    os.environ[DISCOVERY_ENV] = value
    return value, source


@dataclass
class Proc:
    """One process: ``name`` (log prefix), ``argv``; ``may_exit``: exiting with 0 is normal (a player)."""

    name: str
    argv: list
    may_exit: bool = False
    popen: object = None
    lines: list = field(default_factory=list)


def node_argv(module, node_name, params=None, remaps=None):
    """argv running a node module with ``--ros-args`` (name, parameters, remaps)."""
    argv = [sys.executable, "-m", module, "--ros-args", "-r", f"__node:={node_name}"]
    for k, v in (params or {}).items():
        argv += ["-p", f"{k}:={_param_text(v)}"]
    for a, b in (remaps or {}).items():
        argv += ["-r", f"{a}:={b}"]
    return argv


def _param_text(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(str(x) for x in v) + "]"
    return str(v)


def has_module(name):
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def graph_procs(use_sim_time=False, executor=None, params=None):
    """The APO node graph: tracker, contact_detector, path_modeler and (if installed) executor."""
    params = params or {}
    common = {"use_sim_time": use_sim_time}
    nodes = [("tracker", "apo_perception.tracker_node"), ("contact_detector", "apo_msgs_py.contact_detector_node"),
             ("path_modeler", "apo_msgs_py.path_modeler_node")]
    if executor is None:
        executor = has_module("apo_execution.executor_node")
    if executor:
        nodes.append(("executor", "apo_execution.executor_node"))
    return [Proc(name, node_argv(mod, name, {**common, **params.get(name, {})})) for name, mod in nodes]


class Launcher:
    """Runs ``procs``; ``wait()`` returns 0 after a clean stop, 1 when a process died."""

    def __init__(self, procs, out=None, echo=True, env=None):
        self.procs = list(procs)
        self.out = out or sys.stdout
        self.echo = echo
        self.env = env
        self.died = None
        self._lock = threading.Lock()
        self._threads = []

    def log(self, text):
        with self._lock:
            print(text, file=self.out, flush=True)

    def start(self):
        for p in self.procs:
            self._spawn(p)
        return self

    def add(self, proc):
        """Start one more process under this launcher (e.g. a player once listeners are matched)."""
        self.procs.append(proc)
        self._spawn(proc)
        return proc

    def _spawn(self, p):
        p.label = f"{p.name}-{sum(q.name == p.name for q in self.procs[: self.procs.index(p) + 1])}"
        p.popen = subprocess.Popen(p.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                   bufsize=1, start_new_session=True, env=self.env)
        self.log(f"[INFO] [launch]: process started with pid [{p.popen.pid}]: {p.label}")
        th = threading.Thread(target=self._pump, args=(p,), daemon=True)
        th.start()
        self._threads.append(th)

    def _pump(self, p):
        for line in p.popen.stdout:
            line = line.rstrip("\n")
            p.lines.append(line)
            if self.echo:
                self.log(f"[{p.label}] {line}")

    def poll(self):
        """Check the processes: False (and ``died`` set) once one exited when it should not have."""
        for p in self.procs:
            rc = p.popen.poll()
            if rc is None or getattr(p, "reported", False):
                continue
            p.reported = True
            if rc == 0 and p.may_exit:
                self.log(f"[INFO] [launch]: process has finished cleanly [pid {p.popen.pid}]: {p.label}")
                continue
            self.died = p
            self.log(f"[ERROR] [launch]: process has died [pid {p.popen.pid}, exit code {rc}, "
                     f"cmd '{' '.join(p.argv)}']: {p.label}")
            return False
        return True

    def running(self, name):
        return any(p.name == name and p.popen.poll() is None for p in self.procs)

    def stop(self):
        """SIGINT every live process, wait, then SIGTERM, then SIGKILL."""
        for sig, wait in ((signal.SIGINT, STOP_WAIT_S), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            live = [p for p in self.procs if p.popen and p.popen.poll() is None]
            if not live:
                break
            if sig != signal.SIGINT:
                self.log(f"[WARNING] [launch]: sending {sig.name} to {', '.join(p.label for p in live)}")
            for p in live:
                try:
                    os.kill(p.popen.pid, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + wait
            while time.monotonic() < end and any(p.popen.poll() is None for p in live):
                time.sleep(0.02)
        for th in self._threads:
            th.join(timeout=1.0)
        for p in self.procs:
            if p.popen and not getattr(p, "reported", False):
                rc = p.popen.poll()
                level = "INFO" if rc in (0, -signal.SIGINT, 130) else "ERROR"
                self.log(f"[{level}] [launch]: process has finished [pid {p.popen.pid}, exit code {rc}]: {p.label}")

    def wait(self, until=lambda: False):
        """Block until a process dies, ``until()`` is true, or Ctrl-C/SIGTERM; then stop all."""
        stop = threading.Event()
        old = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            while not stop.is_set() and self.poll() and not until():
                if all(p.popen.poll() is not None for p in self.procs):
                    break
                time.sleep(0.05)
        finally:
            if stop.is_set():
                self.log("[WARNING] [launch]: signal received, stopping all processes")
            self.stop()
            for s, h in old.items():
                signal.signal(s, h)
        return 1 if self.died else 0
