"""The one error type for bad input, so every command reports it the same way."""

import json


class InputError(Exception):
    """Bad input: names the file, the place in it (line, field) and the problem.

    ``str(err)`` is the one-line message the command line prints, e.g.
    ``scene.json: fixed[1].polygon: polygon is clockwise``.
    """

    def __init__(self, source, where, problem):
        self.source = str(source)
        self.where = str(where) if where is not None else ""
        self.problem = str(problem)
        super().__init__(str(self))

    def __str__(self):
        place = f"{self.source}: {self.where}" if self.where else self.source
        return f"{place}: {self.problem}"


def read_json(path, what):
    """Parse a JSON file; an unreadable or malformed one raises InputError naming the file
    (``what`` says which kind of file, e.g. "scene file") and the line and column."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise InputError(path, None, f"cannot read {what} ({e.strerror})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(path, f"line {e.lineno} column {e.colno}", f"malformed JSON ({e.msg})") from None
