"""Fixtures of tests/contacts (helpers live in contacts_support.py: a module named conftest is not unique across test folders)."""

from contacts_support import *  # noqa: F403 (re-exports the fixtures)
