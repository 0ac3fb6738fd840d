"""``robustgain demo``: the main job on the shipped two-mass example, end to end.

The spec is read from the package (``robustgain/examples/two_mass.toml``), so the demo
runs from any folder after ``pip install``; ``--spec`` runs it on another file.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from robustgain.errors import InputError

__all__ = ["register"]


def _shown(spec: Path) -> Path:
    """``spec`` as the user would type it here: ``examples/NAME`` in a checkout, relative if below ``.``."""
    here = Path("examples") / spec.name
    try:
        if here.is_file() and here.resolve() == spec.resolve():
            return here
        return spec.resolve().relative_to(Path.cwd().resolve())
    except (OSError, ValueError):
        return spec


def cmd_demo(args: argparse.Namespace) -> int:
    from robustgain.cli import main
    from robustgain.files import example_path

    spec = example_path("two_mass.toml") if args.spec is None else Path(args.spec)
    if not spec.is_file():
        raise InputError(f"--spec {spec}: file not found; leave --spec out to use the shipped two_mass.toml")
    spec = _shown(spec)
    out = Path(args.out)
    print(f"$ robustgain synthesize {spec} --output {out / 'two_mass.json'} --plot {out / 'two_mass_history.png'}")
    status = main(["synthesize", str(spec), "--output", str(out / "two_mass.json"),
                   "--plot", str(out / "two_mass_history.png")])
    if status:
        return status
    print()
    print(f"$ robustgain compare {spec} --gain {out / 'two_mass.json'} --samples {args.samples} --seed 0 "
          f"--plot {out / 'two_mass_compare.png'}")
    return main(["compare", str(spec), "--gain", str(out / "two_mass.json"), "--samples", str(args.samples),
                 "--seed", "0", "--output", str(out / "two_mass_compare.json"),
                 "--plot", str(out / "two_mass_compare.png")])


def register(sub: Any) -> None:
    p = sub.add_parser("demo", help="synthesize and compare gains on the two-mass example",
                       description="Run synthesize and compare on the shipped two_mass.toml "
                       "(see robustgain examples).")
    p.add_argument("--spec", default=None, help="spec file (default: the shipped two_mass.toml)")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--samples", type=int, default=1000, help="sampled plants (default 1000)")
    p.set_defaults(func=cmd_demo)
