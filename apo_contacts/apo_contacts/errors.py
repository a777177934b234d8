"""The one error type for bad input, so every command reports it the same way."""


class InputError(Exception):
    """Bad input: names the file, the place in it (line, field) and the problem.

    ``str(err)`` is the one-line message the command line prints, e.g.
    ``scene.json: fixed[1].polygon: polygon is clockwise``.
    """

    def __init__(self, source, where, problem):
        self.source = str(source)
        self.where = str(where) if where is not None else ""
        self.problem = " ".join(str(problem).split())  # one line, whatever the cause said
        self.where = " ".join(self.where.split())
        super().__init__(str(self))

    def __str__(self):
        place = f"{self.source}: {self.where}" if self.where else self.source
        return f"{place}: {self.problem}"
