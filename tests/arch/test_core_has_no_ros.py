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


def _imports(path, top_level_only=False):
    """Module names a file imports (dotted); top_level_only skips imports inside functions."""
    tree = ast.parse(path.read_text(), filename=str(path))
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def _is_ros(module):
    """A ROS module, or a module of apo_msgs_py that imports one when it is loaded."""
    root = module.split(".")[0]
    if root in ROS_MODULES or root.endswith(ROS_MESSAGE_SUFFIX):
        return True
    if root == "apo_msgs_py":
        file = ROOT / "apo_msgs_py" / (module.replace(".", "/") + ".py")
        if not file.exists():
            file = ROOT / "apo_msgs_py" / module.replace(".", "/") / "__init__.py"
        return not file.exists() or any(_is_ros(m) for m in _imports(file, top_level_only=True))
    return False


@pytest.mark.parametrize("path", list(_core_files()), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_module_imports_no_ros(path):
    bad = {m for m in _imports(path) if _is_ros(m)}
    assert not bad, f"{path.relative_to(ROOT)} imports ROS modules {sorted(bad)}: move that code into a *_node.py wrapper"
