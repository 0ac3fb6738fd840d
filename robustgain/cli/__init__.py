"""Command line of robustgain: ``robustgain <command> ...``.

Each command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the
parsed arguments; returns the exit status).

Exit status: 0 success, 1 infeasible spec (no certified gain), 2 bad input
(one line on standard error naming the field and the fix, no traceback).

Start-up is cheap: the top-level parser lists every command from the command modules'
source (their ``register`` functions' ``add_parser("name", help="...")`` calls, read
with :mod:`ast`), and only the module of the command being run is imported. A module
whose commands cannot be read that way is imported (see :func:`build_parser`).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import sys
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import NoReturn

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
    "examples",
    "identify",
    "robstab",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


@cache
def _commands(module: str) -> tuple[tuple[str, str | None], ...] | None:
    """``(name, help)`` of each top-level command that ``robustgain.cli.<module>.register`` adds.

    Read from the module's source without importing it: the calls ``P.add_parser("name",
    help="...")`` on ``register``'s first parameter ``P``. None when that is not possible
    (no source, a computed name or help text): the caller then imports the module.
    """
    try:
        spec = importlib.util.find_spec(f"{__name__}.{module}")
        tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))  # type: ignore[union-attr, arg-type]
    except (AttributeError, ImportError, OSError, SyntaxError, TypeError, ValueError):
        return None
    reg = next((f for f in tree.body if isinstance(f, ast.FunctionDef) and f.name == "register"), None)
    if reg is None or not reg.args.args:
        return None
    param = reg.args.args[0].arg
    found: list[tuple[str, str | None]] = []
    for node in ast.walk(reg):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "add_parser"
                and isinstance(node.func.value, ast.Name) and node.func.value.id == param):
            continue
        name = node.args[0] if node.args else None
        help_ = next((k.value for k in node.keywords if k.arg == "help"), None)
        if not (isinstance(name, ast.Constant) and isinstance(name.value, str)):
            return None
        if help_ is not None and not (isinstance(help_, ast.Constant) and isinstance(help_.value, str)):
            return None
        found.append((name.value, None if help_ is None else str(help_.value)))
    return tuple(found) or None


def _command_word(argv: Sequence[str]) -> str | None:
    """The command in ``argv`` (the top-level parser has no options that take a value)."""
    for a in argv:
        if a == "--":
            return None
        if not a.startswith("-"):
            return a
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser.

    Parameters
    ----------
    command : str, optional
        The command about to run: its module is imported and registers its full parser.
        Every other command gets a placeholder parser with its name and help line (enough
        for ``robustgain --help``), read from its module's source without importing it; a
        module whose commands cannot be read so is imported too. ``None``: placeholders
        only (a placeholder command cannot be run; :func:`main` always passes the command).
    """
    parser = _Parser(
        prog="robustgain",
        description="Robust gain synthesis and verification for rotor unbalance control.",
    )
    parser.add_argument("--version", action="version", version=f"robustgain {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        listed = _commands(name)
        if listed is None or command in {c for c, _ in listed}:
            importlib.import_module(f"{__name__}.{name}").register(sub)
        else:
            for cmd, help_ in listed:
                sub.add_parser(cmd, help=help_, add_help=False)
    return parser


def _show_warnings(caught: list, *, notes: bool) -> None:
    """Re-show warnings caught during a command; what a model leaves out (``ModelNote``) as plain lines.

    A command refused for bad input shows only its one error line (``notes=False``).
    """
    import warnings

    for w in caught:
        if w.category.__name__ == "ModelNote":
            if notes:
                print(f"robustgain: note: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``robustgain`` script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command_word(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import warnings

    from robustgain.threads import single_blas_thread

    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught, single_blas_thread():  # one BLAS thread: no thrashing
            status = int(args.func(args) or 0)
        _show_warnings(caught, notes=True)
        return status
    except InputError as exc:
        _show_warnings(caught, notes=False)
        print(f"robustgain {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except InfeasibleSpecError as exc:
        _show_warnings(caught, notes=True)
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
