"""Fixtures of tests/graph (helpers live in graph_support.py: a module named conftest is not unique across test folders)."""

from graph_support import *  # noqa: F403 (re-exports the fixtures)
