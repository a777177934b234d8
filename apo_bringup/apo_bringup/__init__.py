"""APO bringup: the whole node graph as processes (``apo launch``), the bundled demo (``apo demo``)
and its benchmark (``apo bench graph``); the top of the package graph, with the bundled bags."""
