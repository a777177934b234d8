"""apo launch / apo demo confine DDS discovery: LOCALHOST unless the option or the environment says otherwise."""

import os
import subprocess
import sys

import pytest

from apo_bringup import launch


@pytest.fixture
def env(monkeypatch):
    monkeypatch.delenv(launch.DISCOVERY_ENV, raising=False)
    return monkeypatch


def test_default_is_localhost_and_is_set_for_the_children(env):
    assert launch.confine_discovery() == ("LOCALHOST", "default")
    assert os.environ[launch.DISCOVERY_ENV] == "LOCALHOST"


def test_the_environment_is_respected_and_the_option_wins(env):
    env.setenv(launch.DISCOVERY_ENV, "subnet")
    assert launch.confine_discovery() == ("SUBNET", launch.DISCOVERY_ENV)
    assert launch.confine_discovery("localhost") == ("LOCALHOST", "--discovery-range")
    assert os.environ[launch.DISCOVERY_ENV] == "LOCALHOST"


def test_unknown_range_in_the_environment_is_one_line_and_exit_2():
    env = {**os.environ, launch.DISCOVERY_ENV: "EVERYWHERE"}
    r = subprocess.run([sys.executable, "-m", "apo_contacts.cli", "launch", "graph"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and not r.stdout
    assert r.stderr.strip() == ("apo launch: error: ROS_AUTOMATIC_DISCOVERY_RANGE: 'EVERYWHERE' is not one of "
                                "LOCALHOST, SUBNET, OFF, SYSTEM_DEFAULT")


def test_unknown_range_option_is_refused_by_the_parser():
    r = subprocess.run([sys.executable, "-m", "apo_contacts.cli", "demo", "--discovery-range", "mars"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--discovery-range" in r.stderr and "MARS" in r.stderr
