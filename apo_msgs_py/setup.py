"""ament_python / pip build script of apo_msgs_py.

Console scripts are ROS nodes (`ros2 run apo_msgs_py <node>`); `apo.commands` entry points
register sub-commands of the `apo` command line (see apo_contacts.cli).
"""
from setuptools import find_packages, setup

PACKAGE = "apo_msgs_py"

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
        "console_scripts": [
            "contact_detector = apo_msgs_py.contact_detector_node:main",
            "path_modeler = apo_msgs_py.path_modeler_node:main",
        ],
        "apo.commands": [
            "bag = apo_msgs_py.cli_bag:register",
            "topic = apo_msgs_py.cli_topic:register",
            "node = apo_msgs_py.cli_node:register",
            "param = apo_msgs_py.cli_param:register",
        ],
    },
)
