"""Command line of robustgain: ``robustgain <command> ...``.

Each command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the
parsed arguments; returns the exit status).

Exit status: 0 success, 1 infeasible spec (no certified gain), 2 bad input
(one line on standard error naming the field and the fix, no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from robustgain import __version__
from robustgain.errors import InfeasibleSpecError, InputError

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

#: Modules of this package that register sub-commands, in --help order.
COMMAND_MODULES: tuple[str, ...] = (
    "demo",
    "aolc",
    "mu",
    "aac",
    "fslq",
    "bench",
    "schedule",
    "robstab",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser."""
    parser = _Parser(
        prog="robustgain",
        description="Robust gain synthesis and verification for rotor unbalance control.",
    )
    parser.add_argument("--version", action="version", version=f"robustgain {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"robustgain.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``robustgain`` script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"robustgain {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except InfeasibleSpecError as exc:
        print(f"robustgain {args.command}: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. `robustgain mu ... --json | head`: the reader left
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"robustgain {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
