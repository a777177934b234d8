"""``apo bench AREA``: benchmarks that print medians (never timed assertions in tests).

Areas come from ``apo.bench`` entry points (``name = module:register``, like ``apo.commands``).
"""

import os
import platform
import sys
from importlib.metadata import entry_points


def register(parser):
    """Benchmarks: print timing and accuracy figures (medians) for one area."""
    sub = parser.add_subparsers(dest="area", metavar="AREA")
    wanted = next((a for a in sys.argv[2:] if not a.startswith("-")), None) if sys.argv[1:2] == ["bench"] else None
    names = {ep.name for ep in entry_points(group="apo.bench")}
    for ep in sorted(entry_points(group="apo.bench"), key=lambda e: e.name):
        if wanted in names and ep.name != wanted:
            continue
        reg = ep.load()
        doc = (reg.__doc__ or "").strip().splitlines()
        reg(sub.add_parser(ep.name, help=doc[0] if doc else None, description=doc[0] if doc else None))
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def machine_line():
    """One line naming the machine a benchmark ran on (for the report)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()} {platform.release()}"
