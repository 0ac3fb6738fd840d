"""The wheel works outside the checkout: build it, install it into a fresh venv, run the commands a user runs.

The wheel is built from a copy of the sources (so the checkout gets no build/ or egg-info) with the
running interpreter's setuptools (no download; ``setuptools>=77`` is in the dev extra). The new venv
gets the test venv's third-party packages through a ``.pth`` line (offline and fast) but not the
checkout: ``PYTHONPATH`` is dropped, the commands run from a temporary folder, and the test asserts
that ``robustgain`` is imported from the new venv. ``bench --smoke`` stands in for ``bench --quick``
(the same code path, reading the shipped examples, in seconds instead of a minute).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _setuptools_ok() -> bool:
    try:
        import setuptools
    except ImportError:
        return False
    return int(setuptools.__version__.split(".")[0]) >= 77


pytestmark = pytest.mark.skipif(not _setuptools_ok(), reason="building the wheel needs setuptools >= 77 "
                                "(in the dev extra: pip install -e '.[dev]')")


def _env(venv: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}", OPENBLAS_NUM_THREADS="1",
               OMP_NUM_THREADS="1", MPLBACKEND="Agg", PYTHONNOUSERSITE="1")
    return env


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 120) -> str:
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{' '.join(cmd)} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}"
    return p.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(ROOT / "robustgain", src / "robustgain",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".*"))
    dist = tmp / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                    "--quiet", "-w", str(dist), str(src)], check=True, capture_output=True, timeout=300)
    wheel = next(dist.glob("robustgain-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  check=True, capture_output=True, text=True).stdout.strip())
    # third-party packages of the test venv (not the checkout: an editable install there is a .pth that a
    # plain path line does not run)
    (purelib / "_test_venv_packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index",
                    "--quiet", str(wheel)], check=True, capture_output=True, timeout=300)
    work = tmp / "work"
    work.mkdir()
    return {"wheel": wheel, "venv": venv, "work": work, "env": _env(venv)}


def test_wheel_contents(installed):
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    assert "robustgain/examples/two_mass.toml" in names and "robustgain/examples/ab13md.npy" in names
    assert "robustgain/schemas/synthesize.schema.json" in names
    assert not any(n.startswith(("tests/", "benchmarks/", "notebooks/")) for n in names)
    meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(installed["wheel"]).read(meta).decode()
    assert "License-Expression: BSD-3-Clause" in text
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)


def test_installed_commands_run_outside_the_checkout(installed):
    venv, work, env = installed["venv"], installed["work"], installed["env"]
    exe = str(venv / "bin" / "robustgain")
    where = _run([str(venv / "bin" / "python"), "-c", "import robustgain; print(robustgain.__file__)"], work, env)
    assert Path(where.strip()).is_relative_to(venv), where  # the wheel's copy, not the checkout's
    out = _run([exe, "examples"], work, env)
    assert "two_mass.toml" in out
    _run([exe, "examples", "copy", "two_mass.toml"], work, env)
    _run([exe, "synthesize", "two_mass.toml", "--output", "syn.json"], work, env)
    res = json.loads((work / "syn.json").read_text())
    assert res["spec_met"] is True
    out = _run([exe, "demo", "--samples", "100", "--out", "demo_out"], work, env)
    assert "robustgain compare" in out and (work / "demo_out" / "two_mass_compare.json").is_file()
    _run([exe, "bench", "--smoke", "--json", "bench.json"], work, env, timeout=300)
    bench = json.loads((work / "bench.json").read_text())
    assert {"AB13MD", "two-mass rate"} <= {r["case"] for r in bench["mu"]}  # the shipped examples were found
    _run([exe, "mu", "--help"], work, env)
