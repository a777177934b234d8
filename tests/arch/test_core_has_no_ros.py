"""The algorithm cores import no ROS: they must run (and be tested) without a graph."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROS_MODULES = {"rclpy", "rosidl_runtime_py", "launch", "launch_ros", "ros2cli"}
ROS_MESSAGE_SUFFIX = "_msgs"
# Modules that are ROS wrappers by design: nodes, and the ROS tools package.
ALLOWED = ("_node.py",)
CORE_PACKAGES = ["apo_contacts", "apo_cspace", "apo_perception", "apo_execution"]


def _core_files():
    for pkg in CORE_PACKAGES:
        for path in sorted((ROOT / pkg / pkg).rglob("*.py")):
            if not path.name.endswith(ALLOWED):
                yield path


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("path", list(_core_files()), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_module_imports_no_ros(path):
    tool = path.name.startswith(("cli_", "bench"))  # command-line front ends may use the topic registry
    bad = {m for m in _imports(path) if m in ROS_MODULES or m.endswith(ROS_MESSAGE_SUFFIX) or (m == "apo_msgs_py" and not tool)}
    assert not bad, f"{path.relative_to(ROOT)} imports ROS modules {sorted(bad)}: move that code into a *_node.py wrapper"
