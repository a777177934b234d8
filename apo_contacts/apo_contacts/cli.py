"""The ``apo`` command line: a dispatcher over sub-commands that packages register.

Each package lists ``apo.commands`` entry points ``name = module:register``; ``register``
receives an argparse sub-parser and sets ``func`` (called with the parsed args, returns an
exit code). Bad input (InputError, a bad argument, an output the system refuses) prints one
line ``apo NAME: error: ...`` and exits 2; no traceback reaches the user.
"""

import argparse
import os
import sys
from importlib.metadata import entry_points

from apo_contacts.errors import InputError

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line ``PROG: error: PROBLEM`` (no usage block), exit 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {' '.join(str(message).split())}\n")


def build_parser(only=None):
    """The argument parser; with ``only``, just that sub-command is loaded (imports are slow:
    a command's module may pull in open3d or pybullet, which the others do not need)."""
    parser = OneLineParser(
        prog="apo", description="APO: assembly plans from observation (planar peg-in-hole and friends)."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for ep in sorted(entry_points(group="apo.commands"), key=lambda e: e.name):
        if only is not None and ep.name != only:
            continue
        register = ep.load()
        doc = (register.__doc__ or "").strip().splitlines()
        p = sub.add_parser(ep.name, help=doc[0] if doc else None, description=doc[0] if doc else None)
        register(p)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    names = {ep.name for ep in entry_points(group="apo.commands")}
    first = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(only=first if first in names else None)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args) or 0)
    except InputError as e:
        print(f"apo {args.command}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:  # the system refused a file the checks let through (disk full, a race)
        what = e.filename if e.filename is not None else type(e).__name__
        print(f"apo {args.command}: error: {what}: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:  # noqa: BLE001 - a bug, said in one line (the traceback is for developers)
        if os.environ.get("APO_TRACEBACK"):
            raise
        print(f"apo {args.command}: error: internal error ({type(e).__name__}: "
              f"{' '.join(str(e).split())[:200]}); set APO_TRACEBACK=1 for the traceback", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        print(f"apo {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
