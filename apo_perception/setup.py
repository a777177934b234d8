"""ament_python / pip build script of apo_perception.

Console scripts are ROS nodes (`ros2 run apo_perception <node>`); `apo.commands` entry points
register sub-commands of the `apo` command line (see apo_contacts.cli).
"""
from setuptools import find_packages, setup

PACKAGE = "apo_perception"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    package_data={PACKAGE: ["data/**/*"]},
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="APO engineers",
    maintainer_email="apo@example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["tracker = apo_perception.tracker_node:main"],
        "apo.commands": [
            "demo-record = apo_perception.cli_record:register",
            "track = apo_perception.cli_track:register",
        ],
        "apo.bench": ["perception = apo_perception.bench:register"],
    },
)
