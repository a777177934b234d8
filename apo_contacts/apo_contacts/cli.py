"""The ``apo`` command line: a dispatcher over sub-commands that packages register.

Each package lists ``apo.commands`` entry points ``name = module:register``; ``register``
receives an argparse sub-parser and sets ``func`` (called with the parsed args, returns an
exit code). Bad input (InputError) prints one line ``apo NAME: error: ...`` and exits 2.
"""

import argparse
import sys
from importlib.metadata import entry_points

from apo_contacts.errors import InputError

EXIT_BAD_INPUT = 2


def build_parser(only=None):
    """The argument parser; with ``only``, just that sub-command is loaded (imports are slow:
    a command's module may pull in open3d or pybullet, which the others do not need)."""
    parser = argparse.ArgumentParser(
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
    except KeyboardInterrupt:
        print(f"apo {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
