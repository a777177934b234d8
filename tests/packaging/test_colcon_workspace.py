"""The workspace as a ROS user builds it: ``colcon build`` of a copy of the repository in a
temporary folder, then each node's installed executable (``install/<pkg>/lib/<pkg>/<exe>``)
comes up on the graph and stops cleanly on Ctrl-C; the bundled bags resolve into the install.
Needs colcon-core, colcon-ros, colcon-python-setup-py and colcon-metadata (requirements.txt)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.graph, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
NODES = {"contact_detector": "apo_msgs_py", "path_modeler": "apo_msgs_py", "tracker": "apo_perception",
         "executor": "apo_execution"}
NOT_SOURCES = shutil.ignore_patterns(".*", "build", "install", "log", "out", "__pycache__", "*.egg-info")
DOMAIN = str(100 + os.getpid() % 100)
TIMEOUT_S = 120.0  # 2 shared cores: node start-up (imports) takes seconds; no test asserts on time


def _install_env(ws):
    """The environment of ``. install/setup.sh`` (what a user sources), on our own domain, localhost."""
    out = subprocess.run(["sh", "-c", ". install/setup.sh && env -0"], cwd=ws, capture_output=True, check=True,
                         env={**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}"}).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    return {**env, "ROS_DOMAIN_ID": DOMAIN, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp("ws") / "apo"
    shutil.copytree(REPO, ws, ignore=NOT_SOURCES)
    build = subprocess.run([str(BIN / "colcon"), "build"], cwd=ws, capture_output=True, text=True,
                           env={**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}"}, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    return ws, _install_env(ws)


def test_colcon_orders_and_installs_every_package(workspace):
    ws, env = workspace
    packages = sorted(p.parent.name for p in REPO.glob("apo_*/package.xml"))
    assert sorted(p.name for p in (ws / "install").iterdir() if p.is_dir()) == packages
    for exe, pkg in NODES.items():
        assert os.access(ws / "install" / pkg / "lib" / pkg / exe, os.X_OK), f"no {pkg}/lib/{pkg}/{exe}"
    probe = ("import json, apo_msgs_py, apo_bringup.cli_launch as c; "
             "print(json.dumps([apo_msgs_py.__file__, str(c.bundled_bag())]))")
    module, bag = json.loads(subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                                            text=True, check=True).stdout)
    install = str(ws / "install")
    assert module.startswith(install), f"apo_msgs_py imported from {module}, not the install"
    assert bag == f"{install}/apo_bringup/share/apo_bringup/bags/peg_in_hole_poses"
    assert (Path(bag) / "metadata.yaml").is_file()
    assert (ws / "install/apo_contacts/bin/apo").is_file()  # on PATH once install/setup.sh is sourced


def test_every_installed_node_comes_up_and_stops_cleanly(workspace):
    import rclpy

    ws, env = workspace
    procs = {exe: subprocess.Popen([str(ws / "install" / pkg / "lib" / pkg / exe)], env=env, cwd=ws,
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                   start_new_session=True)
             for exe, pkg in NODES.items()}
    os.environ.update(ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(f"_packaging_test_{os.getpid()}", context=ctx)
    try:
        end, seen = time.monotonic() + TIMEOUT_S, set()
        while time.monotonic() < end and not seen >= set(NODES) and all(p.poll() is None for p in procs.values()):
            seen = {name for name, ns in node.get_node_names_and_namespaces() if ns == "/"}
            time.sleep(0.2)
        assert seen >= set(NODES), f"not on the graph: {sorted(set(NODES) - seen)}"
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        outputs = {}
        for exe, p in procs.items():
            try:
                outputs[exe] = p.communicate(timeout=30)[0]
            except subprocess.TimeoutExpired:
                p.kill()
                outputs[exe] = p.communicate()[0]
    for exe, p in procs.items():
        assert p.returncode == 0 and "Traceback" not in outputs[exe], f"{exe} (exit {p.returncode}): {outputs[exe]}"


def test_colcon_meta_runs_every_test_folder_once():
    """colcon test runs pytest in each package with colcon.meta's pytest-args: every tests/ folder
    but this one (it builds the workspace itself) belongs to exactly one package."""
    meta = json.loads((REPO / "colcon.meta").read_text())
    assert set(meta) == {"names"}
    assert set(meta["names"]) == {p.parent.name for p in REPO.glob("apo_*/package.xml")}
    folders = [Path(a).name for v in meta["names"].values() for a in v["pytest-args"]]
    for pkg, v in meta["names"].items():
        assert all((REPO / pkg / a).resolve().is_dir() for a in v["pytest-args"]), pkg
    expected = sorted(p.name for p in (REPO / "tests").iterdir() if p.is_dir() and not p.name.startswith((".", "_"))
                      and p.name != "packaging")
    assert sorted(folders) == expected
