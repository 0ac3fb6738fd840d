"""``robustgain examples``: list the example files shipped in the package, or copy one out.

::

    robustgain examples                       # name and first line of each
    robustgain examples copy NAME [DEST]      # DEST: a folder (default .) or a file name

The examples live inside the installed package (``robustgain/examples``, read with
:mod:`importlib.resources`), so they are there after ``pip install`` too. A spec that
names a companion file (``rotor_file = "feedpump_rotor.toml"``) is copied with it.
An existing file is not overwritten unless ``--force`` is given.
"""

from __future__ import annotations

import argparse
import shutil
import tomllib
from pathlib import Path
from typing import Any

from robustgain.errors import InputError

__all__ = ["describe", "register", "run"]


def describe(path: Path) -> str:
    """One line about an example file: its first comment (TOML), docstring line (.py) or shape (.npy)."""
    if path.suffix == ".npy":
        import numpy as np

        a = np.load(path, mmap_mode="r", allow_pickle=False)
        return f"{a.dtype} array of shape {tuple(a.shape)}"
    lines = path.read_text(encoding="utf-8").splitlines()
    if path.suffix == ".py":
        for line in lines:
            if line.strip().strip('"').strip():
                return line.strip().strip('"').strip()
        return ""
    for line in lines:
        if line.startswith("#"):
            return line.lstrip("#").strip()
        if line.strip():
            break
    return ""


def _companions(path: Path) -> list[str]:
    """Other shipped files a TOML spec names in ``*_file`` keys (relative to the spec)."""
    if path.suffix != ".toml":
        return []
    found: list[str] = []

    def walk(d: Any) -> None:
        if isinstance(d, dict):
            for k, v in d.items():
                if k.endswith("_file") and isinstance(v, str) and (path.parent / v).is_file():
                    found.append(v)
                else:
                    walk(v)
        elif isinstance(d, list):
            for v in d:
                walk(v)

    walk(tomllib.loads(path.read_text(encoding="utf-8")))
    return found


def run(args: argparse.Namespace) -> int:
    """List the examples, or copy one; returns the exit status."""
    from robustgain.files import example_names, example_path

    if args.action is None:
        names = example_names()
        width = max(len(n) for n in names) if names else 0
        for n in names:
            print(f"{n:<{width}}  {describe(example_path(n))}")
        print("\ncopy one out with: robustgain examples copy NAME [DEST]")
        return 0
    src = example_path(args.name)
    dest = Path(args.dest)
    target = dest / src.name if dest.is_dir() or args.dest.endswith(("/", "\\")) else dest
    copies = [(src, target)] + [(src.parent / c, target.parent / c) for c in _companions(src)]
    for _, t in copies:
        if t.exists() and not args.force:
            raise InputError(f"examples copy: {t} exists; pass --force to overwrite it or give another DEST")
    for s, t in copies:
        try:
            t.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(s, t)
        except OSError as exc:
            raise InputError(f"examples copy: cannot write {t} ({exc.strerror or exc})") from None
        print(t)
    return 0


def register(subparsers: Any) -> None:
    """Add the ``examples`` sub-command."""
    p = subparsers.add_parser(
        "examples",
        help="list the shipped example specs and matrices, or copy one out",
        description="Without arguments: list the example files shipped in the package. "
        "'copy NAME [DEST]': copy one (and the files it names) to DEST (a folder, default '.', or a file name).",
    )
    p.set_defaults(func=run, action=None)
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    c = sub.add_parser("copy", help="copy one example out", description="Copy a shipped example to DEST.")
    c.add_argument("name", metavar="NAME", help="file name as listed, e.g. two_mass.toml (the suffix may be left out)")
    c.add_argument("dest", metavar="DEST", nargs="?", default=".", help="folder or file name (default .)")
    c.add_argument("--force", action="store_true", help="overwrite existing files")
