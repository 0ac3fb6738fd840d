"""Outputs that say what they mean (issue 15, item 6).

Exit status 1 (with one line on stderr) when a gain fails the spec or diverges; speed units from
the spec; compare's worst cases over all plants with diverging plants counted; ranges that change
a parameter's sign refused; an ``--out`` directory of another spec refused; a spec of another
family pointed at the right command; every spec-reading command's help names docs/spec.md.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from robustgain.aolc import nominal_gain, synthesize
from robustgain.aolc.compare import compare_gains
from robustgain.aolc.spec import load_spec
from robustgain.cli import main
from robustgain.errors import SpecError
from robustgain.specfile import Table
from robustgain.uncertainty import RealParameter

TWO_MASS = "examples/two_mass.toml"
FEEDPUMP = "examples/feedpump.toml"
RPM = 2 * math.pi / 60


def _gain_file(path: Path, A: np.ndarray) -> Path:
    path.write_text(json.dumps({"gain": {"real": A.real.tolist(), "imag": A.imag.tolist()}}), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def two_mass():
    spec = load_spec(TWO_MASS)
    return spec, synthesize(spec.lft, spec.eps, spec.ratio)


@pytest.fixture()
def gains(two_mass, tmp_path):
    spec, res = two_mass
    return (_gain_file(tmp_path / "nominal.json", nominal_gain(spec.lft.nominal)),
            _gain_file(tmp_path / "robust.json", res.gain))


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


# ----------------------------------------------------------------------------- exit status
def test_analyze_exits_1_when_the_gain_diverges(gains, tmp_path, capsys):
    nominal, robust = gains
    out = tmp_path / "cert.json"
    assert main(["analyze", TWO_MASS, "--gain", str(nominal), "-o", str(out)]) == 1
    cap = capsys.readouterr()
    assert "meets the spec: no" in cap.out
    # seed 002, Example 1: the pseudo-inverse gain diverges at k1 = 0.5 (rho = 1.096)
    line = _one_line(cap.err)
    assert line.startswith("robustgain analyze: the gain does not meet the spec") and "diverges at k1 = 0.5" in line
    assert json.loads(out.read_text())["certificate"]["convergence_rate"] > 1  # the report is still written
    assert main(["analyze", TWO_MASS, "--gain", str(robust)]) == 0
    assert capsys.readouterr().err == ""


def test_analyze_band_exits_1_and_counts_diverging_plants(gains, capsys):
    # the robust gain of 1.2 rad/s over 1.3-1.4 rad/s: certified rate > 1, sampled plants diverge
    _, robust = gains
    assert main(["analyze", TWO_MASS, "--gain", str(robust), "--band", "1.3:1.4", "--samples", "200"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "certified rate" in line and "of 200 sampled plants" in line


def test_compare_exits_1_when_the_robust_gain_fails(gains, capsys):
    nominal, robust = gains
    assert main(["compare", TWO_MASS, "--gain", str(nominal), "--samples", "200"]) == 1
    assert "the robust gain does not meet the spec" in _one_line(capsys.readouterr().err)
    assert main(["compare", TWO_MASS, "--gain", str(robust), "--samples", "200"]) == 0
    assert capsys.readouterr().err == ""


def test_schedule_exit_1_says_why_on_stderr(tmp_path, capsys):
    # above 1.2 rad/s the two-mass spec cannot be met (docs/schedule.md)
    rc = main(["schedule", TWO_MASS, "--speeds", "1.3:1.4:0.1", "--workers", "1", "--no-plot",
               "--out", str(tmp_path / "s")])
    assert rc == 1
    assert _one_line(capsys.readouterr().err) == "robustgain schedule: 2 of 2 speeds have no gain certified to the spec"


# ----------------------------------------------------------------------------- units from the spec
@pytest.fixture()
def rpm_spec(tmp_path):
    """The two-mass spec with its speed (1.2 rad/s) written in rpm."""
    text = Path(TWO_MASS).read_text(encoding="utf-8")
    text = text.replace("speed = 1.2\nunit = \"rad/s\"", f"speed = {1.2 / RPM!r}\nunit = \"rpm\"")
    assert 'unit = "rpm"' in text
    path = tmp_path / "two_mass_rpm.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_analyze_band_takes_the_unit_of_the_spec(rpm_spec, gains, tmp_path, capsys):
    _, robust = gains
    implicit, explicit = tmp_path / "implicit.json", tmp_path / "explicit.json"
    main(["analyze", str(rpm_spec), "--gain", str(robust), "--band", "10.5:11.5", "--samples", "50",
          "-o", str(implicit)])
    assert "over 10.5-11.5 rpm" in capsys.readouterr().out
    main(["analyze", str(rpm_spec), "--gain", str(robust), "--band", "10.5:11.5", "--unit", "rpm", "--samples", "50",
          "-o", str(explicit)])
    a, b = json.loads(implicit.read_text()), json.loads(explicit.read_text())
    assert a["band_model"]["low_rad_s"] == pytest.approx(10.5 * RPM, rel=1e-12)
    assert a["band_model"]["high_rad_s"] == pytest.approx(11.5 * RPM, rel=1e-12)
    assert a["certificate"]["convergence_rate"] == b["certificate"]["convergence_rate"]


def test_band_error_names_the_unit_and_where_it_came_from(rpm_spec, gains, capsys):
    _, robust = gains
    assert main(["analyze", str(rpm_spec), "--gain", str(robust), "--band", "11.5:10.5"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "--band '11.5:10.5'" in line
    assert "in rpm (the unit of the spec's [operating] speed; --unit to change)" in line


def test_schedule_takes_the_unit_of_the_spec(rpm_spec, tmp_path, capsys):
    assert main(["schedule", str(rpm_spec), "--speeds", "11:11.4:0.4", "--workers", "1", "--no-plot",
                 "--out", str(tmp_path / "s")]) == 0
    out = capsys.readouterr().out
    assert "point schedule over 11-11.4 rpm" in out
    index = json.loads((tmp_path / "s" / "index.json").read_text())
    assert index["unit"] == "rpm"
    first = json.loads((tmp_path / "s" / index["entries"][0]["file"]).read_text())
    assert first["speed_rad_s"] == pytest.approx(11 * RPM, rel=1e-12)


# ----------------------------------------------------------------------------- compare's worst rows
def test_compare_worst_rows_count_diverging_plants():
    """Feed pump (seed 002, Ex. 2): the nominal gain diverges on some plants, so its worst case over all
    plants is unbounded, although its worst over the converging plants only is below the robust gain's."""
    spec = load_spec(FEEDPUMP)
    res = synthesize(spec.lft, spec.eps, spec.ratio)
    A_nom = nominal_gain(spec.lft.nominal)
    cmp = compare_gains(spec, {"nominal": A_nom, "robust": res.gain}, samples=1000, seed=0, progress=False)
    s = cmp.summary()
    nom, rob = s["nominal"], s["robust"]
    # diverging plants recounted independently: rho(I + A T) of the sampled plants rebuilt from their parameters
    deltas = np.stack([spec.lft.delta_of({n: float(np.real(v[i])) for n, v in cmp.parameters.items()})
                       for i in range(1000)])
    T = spec.lft.upper(deltas)
    rho = np.max(np.abs(np.linalg.eigvals(np.eye(A_nom.shape[0]) + A_nom @ T)), axis=-1)
    assert nom["diverged"] == int(np.count_nonzero(rho >= 1.0)) > 0
    assert nom["worst_steady_ratio_all"] == math.inf and nom["worst_observed_rate_all"] == math.inf
    assert rob["diverged"] == 0 and rob["worst_steady_ratio_all"] == rob["worst_steady_ratio"] < math.inf
    # the row that used to mislead: over converging plants only, the nominal gain looks better
    assert nom["worst_steady_ratio"] < rob["worst_steady_ratio"]
    assert cmp.to_dict()["gains"]["nominal"]["diverged"] == nom["diverged"]


def test_compare_prints_what_each_row_counts(gains, capsys):
    _, robust = gains
    assert main(["compare", TWO_MASS, "--gain", str(robust), "--samples", "1000", "--seed", "0"]) == 0
    rows = {line[:46].strip(): [line[46:62].strip(), line[62:].strip()]  # fixed-width columns
            for line in capsys.readouterr().out.splitlines()[2:]}
    assert rows["worst J_n/J_opt, all plants"][0] == "diverges"          # nominal: some plant diverges
    nominal_conv, robust_conv = (float(x) for x in rows["worst J_n/J_opt, converging plants only"])
    assert robust_conv == float(rows["worst J_n/J_opt, all plants"][1]) and nominal_conv > 1
    assert rows["worst observed rate, all plants"][0] == "diverges"
    assert all(float(x) < 1 for x in rows["worst observed rate, converging plants only"])
    nominal_div, robust_div = rows["diverging plants (rho(I+AT) >= 1)"]
    assert nominal_div.endswith("%)") and int(nominal_div.split()[0]) > 0 and robust_div == "0 (0.0 %)"


# ----------------------------------------------------------------------------- non-physical ranges
def test_percent_150_on_a_spring_is_refused(tmp_path, capsys):
    text = Path(TWO_MASS).read_text(encoding="utf-8").replace("percent = 50", "percent = 150")
    spec = tmp_path / "bad.toml"
    spec.write_text(text, encoding="utf-8")
    out = tmp_path / "r.json"
    assert main(["synthesize", str(spec), "-o", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "[uncertain.k1] key 'percent'" in line and "[-0.5, 2.5]" in line and "allow_sign_change = true" in line
    assert not out.exists()


@pytest.mark.parametrize(("table", "ok"), [
    ({"nominal": 1.0, "percent": 150}, False),
    ({"nominal": 1.0, "percent": 100}, True),                   # down to zero, not below
    ({"nominal": 1.0, "percent": 150, "allow_sign_change": True}, True),
    ({"nominal": 0.0, "plusminus": 0.875, "unit": "N/um"}, True),  # feed pump k3, k4: no sign to keep
    ({"nominal": -1.1, "percent": 20}, True),                   # negative (magnetic) stiffness keeps its sign
    ({"nominal": -1.1, "plusminus": 2.0}, False),
    ({"nominal": 1.0, "range": [-1.0, 3.0]}, False),
    ({"range": [-1.0, 3.0]}, False),                           # nominal = midpoint 1
    ({"range": [-1.0, 1.0]}, True),                            # nominal = midpoint 0
])
def test_sign_change_rule(table, ok):
    def read():
        return RealParameter.from_table("k", Table(table, "uncertain.k"))

    if ok:
        p = read()
        assert (p.lo < 0 < p.nominal or p.nominal < 0 < p.hi) == ("allow_sign_change" in table)
    else:
        with pytest.raises(SpecError, match=r"\[uncertain.k\] key '(percent|plusminus|range)': takes k from"):
            read()


def test_feedpump_zero_nominal_stiffnesses_still_load():
    spec = load_spec(FEEDPUMP)
    k = {p.name: p for p in spec.lft.parameters}
    assert k["k3"].lo < 0 < k["k3"].hi and k["k3"].nominal == 0


def test_negative_damping_is_refused_even_with_allow_sign_change(tmp_path):
    text = Path(TWO_MASS).read_text(encoding="utf-8").replace(
        'dampers = [{ between = [2, 0], c = 1.0 }]', 'dampers = [{ between = [2, 0], c = "c" }]')
    text += "\n[uncertain.c]\nnominal = 1.0\nrange = [-0.5, 1.5]\nallow_sign_change = true\n"
    (tmp_path / "c.toml").write_text(text, encoding="utf-8")
    with pytest.raises(SpecError, match=r"key 'c': \[uncertain.c\] goes down to -0.5 N s/m: a damper must stay >= 0"):
        load_spec(tmp_path / "c.toml")


# ----------------------------------------------------------------------------- schedule --out of another spec
def test_schedule_out_of_another_spec_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["--speeds", "1.1:1.2:0.1", "--workers", "1", "--no-plot", "--out", str(out)]
    assert main(["schedule", TWO_MASS, *args]) == 0
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    other = tmp_path / "other.toml"
    other.write_text(Path(TWO_MASS).read_text().replace("performance_ratio = 1.25", "performance_ratio = 1.3"))
    capsys.readouterr()
    assert main(["schedule", str(other), *args]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"--out {out}: holds results of another spec or other targets" in line and "fresh --out" in line
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before  # nothing recomputed or overwritten
    assert main(["schedule", TWO_MASS, *args]) == 0                  # the same spec still resumes
    assert "0 computed, 2 reused" in capsys.readouterr().out


# ----------------------------------------------------------------------------- families and help
@pytest.mark.parametrize(("command", "spec", "hint"), [
    (["synthesize"], "examples/aac_disk.toml", "this is an AAC spec ([gains], [imbalance])"),
    (["analyze", "--gain", "g.json"], "examples/aac_spinup.toml", "use `robustgain aac map|simulate|verify"),
    (["compare"], "examples/lee_ha_rotor.toml", "this is an FS-LQ spec ([rotor], [design])"),
    (["schedule", "--speeds", "1:2:1", "--out", "OUT"], "examples/lee_ha_rotor.toml", "use `robustgain fslq design"),
])
def test_spec_of_another_family_names_the_right_command(command, spec, hint, tmp_path, capsys):
    argv = [command[0], spec, *[str(tmp_path / "o") if a == "OUT" else a for a in command[1:]]]
    assert main(argv) == 2
    assert hint in _one_line(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["synthesize", "analyze", "compare", "schedule"])
def test_help_points_to_the_spec_reference(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert "docs/spec.md" in " ".join(capsys.readouterr().out.split())


def test_spec_reference_documents_the_sign_rule():
    doc = Path("docs/spec.md").read_text(encoding="utf-8")
    assert "allow_sign_change" in doc


@pytest.mark.parametrize(("spec", "family", "hint"), [
    (TWO_MASS, "aac", "this is a convergent-control spec ([targets]), not an AAC one: use `robustgain synthesize"),
    (FEEDPUMP, "fslq", "not an FS-LQ one: use `robustgain synthesize|analyze|compare|schedule examples/feedpump"),
    ("examples/lee_ha_rotor.toml", "aac", "this is an FS-LQ spec"),
])
def test_check_family_for_the_other_commands(spec, family, hint):
    # the one-line call the aac / fslq commands make before reading their spec
    from robustgain.cli._common import check_family

    with pytest.raises(SpecError, match=re.escape(hint)):
        check_family(spec, family)
    check_family(spec, _family_of(spec))  # its own family passes


def _family_of(spec):
    from robustgain.cli._common import spec_family
    from robustgain.specfile import load_toml

    return spec_family(load_toml(spec).data)
