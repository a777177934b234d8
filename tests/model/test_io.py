"""Observation CSV reading: every kind of bad input gives one InputError naming file + line."""

import numpy as np
import pytest

from apo_contacts.errors import InputError
from apo_cspace.io import read_observations, write_json, write_observations


def _write(tmp_path, text):
    p = tmp_path / "obs.csv"
    p.write_text(text)
    return p


def test_round_trip_with_extra_columns(tmp_path):
    t = np.array([0.0, 0.1, 0.2])
    q = np.array([[0.0, 0.1, 0.01], [0.001, 0.09, 0.02], [0.002, 0.08, -0.01]])
    p = tmp_path / "o.csv"
    write_observations(p, t, q, extra={"fitness": np.array([1.0, 0.9, 0.8])})
    assert p.read_text().splitlines()[0] == "t,x,y,theta,fitness"
    t2, q2 = read_observations(p)
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_array_equal(q2, q)


@pytest.mark.parametrize(
    "text, where, problem",
    [
        ("", "line 1", "empty file"),
        ("t,x,y\n0,0,0\n", "line 1", "header"),
        ("t,x,y,theta\n", "line 2", "no observations"),
        ("t,x,y,theta\n0,0,0,0\n0.1,0,abc,0\n", "line 3", "y is not a number"),
        ("t,x,y,theta\n0,0,0,nan\n", "line 2", "theta is not finite"),
        ("t,x,y,theta\n0,0,0,0\n0,0,0,0\n", "line 3", "not after"),
        ("t,x,y,theta\n0.2,0,0,0\n0.1,0,0,0\n", "line 3", "not after"),
        ("t,x,y,theta\n0,0,0\n", "line 2", "at least 4 columns"),
    ],
)
def test_bad_input(tmp_path, text, where, problem):
    p = _write(tmp_path, text)
    with pytest.raises(InputError) as e:
        read_observations(p)
    assert e.value.where == where
    assert problem in e.value.problem
    assert str(p) in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_observations(tmp_path / "nope.csv")


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    out = tmp_path / "m.json"
    with pytest.raises(TypeError):
        write_json(out, {"bad": object()})
    assert list(tmp_path.iterdir()) == []
