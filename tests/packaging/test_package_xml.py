"""Each package.xml declares exactly what its code imports (by rosdep key), the packages form
a DAG (each imports only packages below it), and every test folder's imports are covered by
its package's dependencies (colcon.meta maps folders to packages)."""

import ast
import json
import re
import sys
import xml.etree.ElementTree as ET
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent.name for p in REPO.glob("apo_*/package.xml"))
# Python module -> rosdep key (rosdistro rosdep/python.yaml); ROS packages import under their own name.
KEYS = {"numpy": "python3-numpy", "shapely": "python3-shapely", "matplotlib": "python3-matplotlib",
        "cv2": "python3-opencv", "yaml": "python3-yaml", "open3d": "python3-open3d-pip",
        "pybullet": "python3-pybullet-pip", "pybullet_utils": "python3-pybullet-pip",
        "rosbags": "python3-rosbags-pip", "mcap": "mcap-ros2-support", "mcap_ros2": "mcap-ros2-support",
        "pytest": "python3-pytest", "hypothesis": "python3-hypothesis"}
ROS = re.compile(r"^(rclpy|ament_index_python|std_srvs|rcl_interfaces|builtin_interfaces|rosidl_parser|\w+_msgs)$")
# pip-only imports without a rosdep key (see the comment in that package.xml)
NO_KEY = {"apo_execution": {"ompl"}}


def _imports(folder):
    """Top-level names of every module the .py files under ``folder`` import (lazily too)."""
    names = set()
    for path in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names)


def _key(module):
    if module in KEYS:
        return KEYS[module]
    if module.startswith("apo_") or ROS.match(module):
        return module
    return None


def _depends(pkg, kinds=("exec_depend",)):
    root = ET.parse(REPO / pkg / "package.xml").getroot()
    return {e.text.strip() for kind in kinds for e in root.iter(kind)}


def _launched(pkg):
    """Packages whose node modules ``pkg`` starts as processes (module names in its sources)."""
    text = "".join(p.read_text() for p in (REPO / pkg / pkg).rglob("*.py"))
    return set(re.findall(r'"(apo_\w+)\.\w+_node"', text)) - {pkg}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_declares_exactly_what_the_code_imports(pkg):
    root = ET.parse(REPO / pkg / "package.xml").getroot()
    assert root.get("format") == "3" and root.findtext("license") == "Apache-2.0"
    assert root.findtext("export/build_type") == "ament_python"
    imported = _imports(REPO / pkg / pkg) - {pkg} - NO_KEY.get(pkg, set())
    unknown = sorted(m for m in imported if _key(m) is None)
    assert not unknown, f"{pkg} imports {unknown}: add their rosdep keys to KEYS (rosdistro rosdep/*.yaml)"
    wanted = {_key(m) for m in imported} | _launched(pkg)
    declared = _depends(pkg)
    assert declared == wanted, f"{pkg}: missing {sorted(wanted - declared)}, not imported {sorted(declared - wanted)}"


def test_the_packages_form_a_dag():
    graph = {pkg: {d for d in _depends(pkg) if d in PACKAGES} for pkg in PACKAGES}
    try:
        order = list(TopologicalSorter(graph).static_order())
    except CycleError as e:
        pytest.fail(f"dependency cycle: {e.args[1]}")
    assert order[0] == "apo_contacts" and order[-1] == "apo_bringup"


def _closure(pkg):
    seen, todo = set(), [pkg]
    while todo:
        p = todo.pop()
        if p not in seen:
            seen.add(p)
            todo += [d for d in _depends(p) if d in PACKAGES]
    return seen


@pytest.mark.parametrize("pkg", PACKAGES)
def test_each_test_folder_imports_only_what_its_package_provides(pkg):
    folders = json.loads((REPO / "colcon.meta").read_text())["names"][pkg]["pytest-args"]
    provided = set()
    for p in _closure(pkg):
        provided |= _depends(p, ("exec_depend", "test_depend") if p == pkg else ("exec_depend",)) | {p}
    local = {p.stem for f in folders for p in (REPO / pkg / f).resolve().rglob("*.py")}
    imported = set()
    for f in folders:
        imported |= _imports((REPO / pkg / f).resolve())
    needed = {_key(m) or m for m in imported - local - NO_KEY.get(pkg, set())}
    assert needed <= provided, f"tests of {pkg} import {sorted(needed - provided)} that its package.xml does not provide"
