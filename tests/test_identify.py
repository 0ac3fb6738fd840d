"""Identification of influence coefficients from trial runs: coverage of the confidence sets on known
plants (two-mass, feed pump), the file formats, the command, and its bad inputs."""

from __future__ import annotations

import math
import textwrap
import warnings

import numpy as np
import pytest

from robustgain.aolc import synthesize
from robustgain.aolc.identify import TrialRuns, coverage, identify, load_runs, simulate_runs
from robustgain.aolc.spec import ModelNote, load_spec
from robustgain.cli import main
from robustgain.errors import InputError
from robustgain.plants import two_mass_example


def _two_mass():
    m = two_mass_example()
    T = m.influence(1.2)
    X0 = m.with_inputs(np.array([[1.0], [0.0]])).influence(1.2)[:, 0]  # unit unbalance force on m1
    return T, X0


def _trials(m: int, repeats: int, scale: float) -> np.ndarray:
    """A baseline and one trial per actuator (at 0 deg, then 90 deg), each block repeated."""
    one = [np.zeros(m)] + [scale * np.eye(m)[k] * (1j if r else 1) for r in (0, 1) for k in range(m)]
    return np.array(one * repeats, complex)


def _floor(conf: float, n: int) -> float:
    """Lowest coverage consistent (3 sigma) with a true coverage of at least ``conf`` over ``n`` repeats."""
    return conf - 3 * math.sqrt(conf * (1 - conf) / n)


def test_scalar_disc_has_the_stated_coverage_exactly():
    # one sensor, one actuator: the disc is the exact F(2, 2 nu) set, no Bonferroni, so its coverage
    # equals the confidence level (within Monte-Carlo error), not only exceeds it
    T, X0 = _two_mass()
    res = coverage(T[:1], X0[:1], _trials(1, 2, 0.5), 0.02, confidence=0.9, repeats=1500, seed=3)
    sd = math.sqrt(0.9 * 0.1 / 1500)
    assert abs(res["element"] - 0.9) <= 3.5 * sd, res


@pytest.mark.parametrize("conf", [0.8, 0.95])
def test_two_mass_coverage_at_least_the_confidence(conf):
    T, X0 = _two_mass()
    res = coverage(T, X0, _trials(1, 2, 0.5), 0.02, confidence=conf, repeats=600, seed=1)
    assert res["element"] >= _floor(conf, 600), res
    assert res["full"] >= _floor(conf, 600), res


def test_feedpump_coverage_at_least_the_confidence():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelNote)
        spec = load_spec("examples/feedpump.toml")
    T = spec.lft.nominal
    X0 = spec.uncontrolled_vibration()
    m = T.shape[1]
    noise = 0.02 * np.abs(T).max()
    res = coverage(T, X0, _trials(m, 2, 1.0), noise, confidence=0.9, repeats=300, seed=2)
    assert res["element"] >= _floor(0.9, 300), res
    assert res["full"] >= _floor(0.9, 300), res


def test_estimate_is_exact_without_noise_and_sets_shrink_with_repeats():
    T, X0 = _two_mass()
    U = _trials(1, 2, 0.5)
    rng = np.random.default_rng(0)
    runs = TrialRuns(U, X0[None, :] + U @ T.T + 1e-9 * rng.standard_normal((U.shape[0], 2)))
    est = identify(runs, 0.95)
    assert np.allclose(est.T_hat, T, atol=1e-8) and np.allclose(est.X0_hat, X0, atol=1e-8)
    r2 = identify(simulate_runs(T, X0, _trials(1, 2, 0.5), 0.02, np.random.default_rng(5))).element_radius
    r8 = identify(simulate_runs(T, X0, _trials(1, 8, 0.5), 0.02, np.random.default_rng(5))).element_radius
    assert np.all(r8 < r2)


RUNS_TOML = textwrap.dedent('''
    name = "two-mass trial runs"
    confidence = 0.9
    actuators = ["force on m2"]
    sensors = ["x1", "x2"]
    {runs}
''')


def _runs_files(tmp_path):
    T, X0 = _two_mass()
    runs = simulate_runs(T, X0, _trials(1, 2, 0.5), 0.02, np.random.default_rng(7))
    blocks = []
    for u, x in zip(runs.trials, runs.vibration):
        u, x = [complex(v) for v in u], [complex(v) for v in x]
        blocks.append(f"[[runs]]\ntrial = {{ real = [{u[0].real!r}], imag = [{u[0].imag!r}] }}\n"
                      f"vibration = {{ magnitude = [{abs(x[0])!r}, {abs(x[1])!r}], "
                      f"phase_deg = [{math.degrees(np.angle(x[0]))!r}, {math.degrees(np.angle(x[1]))!r}] }}\n")
    toml = tmp_path / "runs.toml"
    toml.write_text(RUNS_TOML.format(runs="\n".join(blocks)))
    lines = ["run,u1_re,u1_im,x1_re,x1_im,x2_mag,x2_deg"]
    for i, (u, x) in enumerate(zip(runs.trials, runs.vibration)):
        u, x = [complex(v) for v in u], [complex(v) for v in x]
        lines.append(f"r{i},{u[0].real!r},{u[0].imag!r},{x[0].real!r},{x[0].imag!r},{abs(x[1])!r},"
                     f"{math.degrees(np.angle(x[1]))!r}")
    csv = tmp_path / "runs.csv"
    csv.write_text("\n".join(lines) + "\n")
    return toml, csv, runs


def test_toml_and_csv_read_the_same_runs(tmp_path):
    toml, csv, runs = _runs_files(tmp_path)
    a, meta = load_runs(toml)
    b, _ = load_runs(csv)
    assert meta["confidence"] == 0.9 and a.sensors == ("x1", "x2")
    assert np.allclose(a.vibration, runs.vibration) and np.allclose(b.vibration, runs.vibration)
    assert np.allclose(identify(a).T_hat, identify(b).T_hat)


@pytest.mark.parametrize("kind", ["element", "full"])
def test_identify_command_writes_a_spec_synthesize_accepts(tmp_path, capsys, kind):
    toml, _, runs = _runs_files(tmp_path)
    out = tmp_path / "identified.toml"
    assert main(["identify", str(toml), "--speed", "1.2", "--unit", "rad/s", "--uncertainty", kind,
                 "--rate", "0.9", "--ratio", "1.5", "--output", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    spec = load_spec(out)
    est = identify(runs, 0.9)
    assert np.allclose(spec.lft.nominal, est.T_hat)
    assert np.allclose(spec.uncontrolled_vibration(), est.X0_hat)  # the baseline: compare's X0, not random
    assert str(spec.lft.structure) == ("c1 c1" if kind == "element" else "f2x1")
    res = synthesize(spec.lft, spec.eps, spec.ratio)
    assert res.certificate.convergence_rate <= 0.9


BAD = [
    (["--speed", "-3"], "--speed"),
    (["--speed", "1.2", "--confidence", "1.5"], "--confidence"),
    (["--speed", "1.2", "--unit", "rpms"], "--unit"),
    (["--speed", "1.2", "--ratio", "0.5"], "--ratio"),
]


@pytest.mark.parametrize(("args", "needle"), BAD, ids=[b[1] for b in BAD])
def test_bad_options_one_line_exit_2(tmp_path, capsys, args, needle):
    toml, _, _ = _runs_files(tmp_path)
    out = tmp_path / "o.toml"
    assert main(["identify", str(toml), *args, "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()


BAD_FILES = [
    ("runs.toml", "confidence = 0.9\n[[runs]]\ntrial = [0.0]\nvibration = [1.0, 2.0]\n", "need at least 3"),
    ("runs.toml", "[[runs]]\ntrial = [0.0]\nvibration = [1.0]\nvibraton = [1.0]\n", "unknown key 'vibraton'"),
    ("runs.toml", "[[runs]]\ntrial = 'a'\nvibration = [1.0]\n", "'trial'"),
    ("runs.toml", ("[[runs]]\ntrial = [0.0]\nvibration = [1.0]\n" * 3), "do not determine T"),
    ("runs.csv", "run,u1_re,u1_im,x1_re,x1_im\nr1,0,0,1,zero\n", "'x1_im'"),
    ("runs.csv", "run,u1_re,x1_re,x1_im\nr1,0,1,0\n", "u1"),
    ("runs.csv", "run,v1_re,v1_im\nr1,0,0\n", "column 'v1_re'"),
    ("runs.txt", "x", "expected a .toml or .csv"),
    ("runs.toml", ("[[runs]]\ntrial = [0.0]\nvibration = [1.0]\n[[runs]]\ntrial = [1.0]\nvibration = [2.0]\n"
                   "[[runs]]\ntrial = [0.0]\nvibration = [1.0]\n"), "zero residuals"),
]


@pytest.mark.parametrize(("fname", "text", "needle"), BAD_FILES, ids=[b[2] for b in BAD_FILES])
def test_bad_runs_files_one_line_exit_2(tmp_path, capsys, fname, text, needle):
    p = tmp_path / fname
    p.write_text(text)
    out = tmp_path / "o.toml"
    assert main(["identify", str(p), "--speed", "3000", "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "Traceback" not in err, err
    assert not out.exists()


def test_confidence_out_of_range_is_refused():
    T, X0 = _two_mass()
    with pytest.raises(InputError, match="confidence"):
        identify(simulate_runs(T, X0, _trials(1, 2, 0.5), 0.02, np.random.default_rng(0)), 1.0)


def test_the_csv_example_in_the_docs_identifies(tmp_path, capsys):
    import re
    from pathlib import Path

    block = re.search(r"```csv\n(.*?)```", Path("docs/spec.md").read_text(encoding="utf-8"), flags=re.S).group(1)
    p = tmp_path / "runs.csv"
    p.write_text(block)
    out = tmp_path / "spec.toml"
    assert main(["identify", str(p), "--speed", "3000", "--output", str(out)]) == 0, capsys.readouterr().err
    spec = load_spec(out)
    assert spec.lft.shape == (2, 1) and str(spec.lft.structure) == "c1 c1"
