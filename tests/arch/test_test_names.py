"""Test modules need unique basenames: the suite runs without __init__.py files, so pytest
imports two tests/*/test_x.py as the same module and stops the whole run at collection."""

from collections import Counter
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def test_test_module_basenames_are_unique():
    names = Counter(p.name for p in TESTS.rglob("*.py") if p.name != "conftest.py")
    assert not [n for n, k in names.items() if k > 1]
