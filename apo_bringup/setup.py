"""ament_python / pip build script of apo_bringup.

`apo.commands` entry points register sub-commands of the `apo` command line (see apo_contacts.cli).
The bundled bags (the repository's bags/ folder) install as share/apo_bringup/bags/<bag>/.
"""
import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "apo_bringup"
BAGS = os.path.join("..", "bags")  # data_files sources are relative to this folder


def bag_files():
    """(install folder, files) of every bundled bag folder."""
    return [(f"share/{PACKAGE}/bags/{os.path.basename(d)}", sorted(glob(os.path.join(d, "*"))))
            for d in sorted(glob(os.path.join(BAGS, "*"))) if os.path.isfile(os.path.join(d, "metadata.yaml"))]


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        *bag_files(),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="APO engineers",
    maintainer_email="apo@example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "apo.commands": [
            "launch = apo_bringup.cli_launch:register",
            "demo = apo_bringup.cli_demo:register",
        ],
        "apo.bench": ["graph = apo_bringup.bench_graph:register"],
    },
)
