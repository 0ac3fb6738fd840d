"""Certified gain schedules (robustgain.schedule, ``robustgain schedule``).

Small schedules of the two-mass example (seed 002, Example 1; examples/two_mass.toml) near its
design speed 1.2 rad/s. What is checked:

* serial, local process pool and Dask LocalCluster runs give identical gains and certificates;
* a run killed with SIGKILL and run again completes, recomputes no finished speed and equals an
  uninterrupted run; files of another spec/targets are not reused;
* band mode: the covering and its certificates do not depend on the number of workers;
* bad input: one line, exit status 2, no traceback.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from robustgain.cli import main
from robustgain.files import complex_from_json
from robustgain.schedule import (
    band_search,
    chains,
    parse_speeds,
    run_band_schedule,
    run_point_schedule,
)

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "examples" / "two_mass.toml"
GRID = "1.0:1.2:0.1"          # three speeds, rad/s
CHAIN = 2                      # chains (1.0, 1.1) and (1.2,)
BAND_GRID = "1.0:1.1:0.05"     # three speeds: one band gain covers them
ENV = {**os.environ, "ROBUSTGAIN_PROGRESS": "0", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def results(sched):
    """The deterministic part of a schedule: per-entry results (gains, certificates, histories)."""
    return [(getattr(e, "speed", None), getattr(e, "low", None), getattr(e, "high", None), e.result)
            for e in sched.entries]


def file_results(out: Path) -> dict[str, dict]:
    return {p.name: json.loads(p.read_text())["result"] for p in sorted(out.glob("speed_*.json"))}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return out, run_point_schedule(SPEC, parse_speeds(GRID), out, workers=1, chain=CHAIN, show_progress=False)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        yield c


# ----------------------------------------------------------------------------- grid and search
def test_parse_speeds_includes_the_end_and_rounds():
    assert parse_speeds("1.0:1.4:0.1") == (1.0, 1.1, 1.2, 1.3, 1.4)
    assert parse_speeds("500:6000:200")[-2:] == (5900.0, 6000.0)
    assert parse_speeds(" 3000 ") == (3000.0,)


@pytest.mark.parametrize("text", ["6000:500:200", "500:6000:0", "500:6000:-5", "a:b:c", "1:2", "0:10:1",
                                  "", "1:inf:1", "nan"])
def test_parse_speeds_refuses(text):
    from robustgain.errors import InputError

    with pytest.raises(InputError, match="--speeds"):
        parse_speeds(text)


def test_chains_do_not_depend_on_anything_but_the_grid():
    assert chains(5, 2) == [(0, 1), (2, 3), (4,)]
    assert chains(3, 10) == [(0, 1, 2)]


@pytest.mark.parametrize("limit", [0, 1, 2, 5, 9, 10, 17])
@pytest.mark.parametrize("width", [1, 2, 3, 7])
def test_band_search_finds_the_monotone_limit_for_any_width(limit, width):
    asked: list[int] = []

    def ok(j):
        asked.append(j)
        return j <= limit

    n = 18
    assert band_search(n, 0, ok, prefetch=lambda ends: None, width=width) == min(max(limit, 0), n - 1)
    serial_calls: list[int] = []
    band_search(n, 0, lambda j: serial_calls.append(j) or j <= limit)
    assert asked == serial_calls  # the search itself never depends on the width


# ----------------------------------------------------------------------------- point mode
def test_serial_schedule_files_and_index(serial):
    out, sched = serial
    assert [e.speed for e in sched.entries] == [1.0, 1.1, 1.2]
    assert all(e.spec_met for e in sched.entries)  # the two-mass spec is met from 1.0 to 1.2 rad/s
    for e in sched.entries:
        assert e.rate() <= 0.9 and e.ratio() <= 1.25
    # the nominal gain is not certified at the design speed (seed 002, Example 1)
    assert sched.entries[2].rate("nominal") > 1.0
    # warm start along the chain only
    assert [e.result["warm_start"] for e in sched.entries] == [False, True, False]
    index = json.loads((out / "index.json").read_text())
    assert [r["speed"] for r in index["entries"]] == [1.0, 1.1, 1.2]
    row = index["entries"][1]
    A = complex_from_json(row["gain"])
    assert A.shape == (1, 2) and np.allclose(A, sched.entries[1].gain, rtol=0, atol=0)
    assert {"speed", "unit", "rate", "ratio", "nominal_rate", "nominal_ratio", "spec_met", "file"} <= set(row)
    csv = (out / "index.csv").read_text().splitlines()
    assert csv[0] == "speed,unit,spec_met,rate,ratio,nominal_rate,nominal_ratio,file" and len(csv) == 4
    assert sorted(p.name for p in out.glob("speed_*.json")) == ["speed_1.1.json", "speed_1.2.json", "speed_1.json"]


def test_process_pool_equals_serial(serial, tmp_path):
    _, ref = serial
    sched = run_point_schedule(SPEC, parse_speeds(GRID), tmp_path, workers=2, chain=CHAIN, show_progress=False)
    assert sched.workers == 2
    assert results(sched) == results(ref)


def test_dask_cluster_equals_serial(serial, cluster, tmp_path):
    out_ref, ref = serial
    sched = run_point_schedule(SPEC, parse_speeds(GRID), tmp_path, dask=cluster.scheduler_address, chain=CHAIN,
                               show_progress=False)
    assert sched.workers == 2
    assert results(sched) == results(ref)
    assert file_results(tmp_path) == file_results(out_ref)


def test_resume_reuses_only_files_of_the_same_spec_and_targets(serial, tmp_path):
    out_ref, ref = serial
    out = tmp_path / "out"
    shutil.copytree(out_ref, out)
    again = run_point_schedule(SPEC, parse_speeds(GRID), out, workers=1, chain=CHAIN, show_progress=False)
    assert again.computed == 0 and results(again) == results(ref)
    # other targets: same speeds, nothing reused
    other = tmp_path / "other.toml"
    other.write_text(SPEC.read_text().replace("performance_ratio = 1.25", "performance_ratio = 1.3"))
    changed = run_point_schedule(other, (1.2,), out, workers=1, chain=CHAIN, show_progress=False)
    assert changed.computed == 1
    assert json.loads((out / "speed_1.2.json").read_text())["spec_hash"] == changed.spec_hash != ref.spec_hash
    # a different chaining is another context: 1.1 started cold is not 1.1 warm-started from 1.0
    cold = run_point_schedule(SPEC, (1.1,), tmp_path / "cold", workers=1, chain=CHAIN, show_progress=False)
    assert not cold.entries[0].result["warm_start"]
    shutil.copy(tmp_path / "cold" / "speed_1.1.json", out / "speed_1.1.json")
    fixed = run_point_schedule(SPEC, parse_speeds(GRID), out, workers=1, chain=CHAIN, show_progress=False)
    assert fixed.computed == 2  # 1.1 (wrong context) and 1.2 (other targets)
    assert results(fixed) == results(ref)


def test_kill_and_resume(tmp_path):
    grid = "0.8:1.2:0.05"  # nine speeds: the kill lands well before the end
    ref_out = tmp_path / "ref"
    run_point_schedule(SPEC, parse_speeds(grid), ref_out, workers=1, show_progress=False)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "robustgain", "schedule", str(SPEC), "--speeds", grid,
           "--workers", "1", "--out", str(out), "--no-plot"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("speed_*.json")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.communicate()
    done = sorted(out.glob("speed_*.json"))
    assert 1 <= len(done) < 9, "the run should be killed after its first speed"
    first = {p.name: json.loads(p.read_text()) for p in done}  # every file there is complete JSON
    assert not (out / "index.json").exists()
    res = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert f"{9 - len(done)} computed, {len(done)} reused" in res.stdout
    for name, d in first.items():  # not recomputed
        again = json.loads((out / name).read_text())
        assert again["computed_at"] == d["computed_at"] and again == d
    assert file_results(out) == file_results(ref_out)
    assert json.loads((out / "index.json").read_text())["entries"] == \
        json.loads((ref_out / "index.json").read_text())["entries"]


# ----------------------------------------------------------------------------- band mode
@pytest.fixture(scope="module")
def band_serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("band")
    return out, run_band_schedule(SPEC, parse_speeds(BAND_GRID), out, workers=1, show_progress=False)


def test_band_schedule_covers_with_one_certified_gain(band_serial):
    out, sched = band_serial
    assert [(e.low, e.high) for e in sched.entries] == [(1.0, 1.1)]
    e = sched.entries[0]
    assert e.spec_met and e.rate() <= 0.9 and e.ratio() <= 1.25
    assert e.result["mu_rate"] < 1 and e.result["mu_performance"] < 1
    assert sched.gaps == () and sched.gains_used == 1
    index = json.loads((out / "index.json").read_text())
    assert index["mode"] == "band" and index["entries"][0]["low"] == 1.0 and index["entries"][0]["high"] == 1.1
    assert complex_from_json(index["entries"][0]["gain"]).shape == (1, 2)


def test_band_schedule_on_dask_equals_serial(band_serial, cluster, tmp_path):
    _, ref = band_serial
    sched = run_band_schedule(SPEC, parse_speeds(BAND_GRID), tmp_path, dask=cluster.scheduler_address,
                              show_progress=False)
    assert results(sched) == results(ref) and sched.gaps == ref.gaps


def test_band_resume_recomputes_nothing(band_serial, tmp_path):
    out_ref, ref = band_serial
    out = tmp_path / "b"
    shutil.copytree(out_ref, out)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.rglob("*.json") if not p.name.startswith("index")}
    again = run_band_schedule(SPEC, parse_speeds(BAND_GRID), out, workers=1, show_progress=False)
    assert again.computed == 0 and results(again) == results(ref)
    assert stamps == {p.name: p.stat().st_mtime_ns for p in out.rglob("*.json") if not p.name.startswith("index")}


# ----------------------------------------------------------------------------- command line
def test_cli_prints_the_table_and_writes_the_plot(serial, tmp_path, capsys):
    out_ref, _ = serial
    out = tmp_path / "cli"
    shutil.copytree(out_ref, out)
    rc = main(["schedule", str(SPEC), "--speeds", GRID, "--chain", str(CHAIN), "--workers", "1", "--out", str(out),
               "--plot", str(tmp_path / "s.png")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "point schedule over 1-1.2 rad/s (3 speeds)" in text and "0 computed, 3 reused" in text
    assert (tmp_path / "s.png").stat().st_size > 1000


@pytest.mark.parametrize("args, message", [
    (["--speeds", "6000:500:200"], "expected START < STOP"),
    (["--speeds", "500:6000:0"], "expected STEP > 0"),
    (["--speeds", "500:x:200"], "is not a number"),
    (["--speeds", "1:2:0.5", "--workers", "0"], "--workers 0"),
    (["--speeds", "1:2:0.5", "--workers", "two"], "--workers 'two'"),
    (["--speeds", "1:2:0.5", "--unit", "rps"], "--unit 'rps'"),
    (["--speeds", "1:2:0.5", "--plot", "x.gif"], "--plot"),
    (["--speeds", "1:2:0.5", "--chain", "0"], "--chain 0"),
])
def test_bad_input_one_line_exit_2(args, message, tmp_path, capsys):
    rc = main(["schedule", str(SPEC), *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_out_pointing_to_a_file_subprocess(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    res = subprocess.run([sys.executable, "-m", "robustgain", "schedule", str(SPEC), "--speeds", "1:2:0.5",
                          "--out", str(f)], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "--out" in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_spec_without_structural_model_is_refused(tmp_path, capsys):
    spec = tmp_path / "infl.toml"
    spec.write_text('name = "x"\n[plant]\nkind = "influence"\nT_hat = [[1.0], [0.5]]\nelement_radius = 0.1\n'
                    '[operating]\nspeed = 1.0\n[targets]\nconvergence_rate = 0.9\nperformance_ratio = 1.25\n')
    rc = main(["schedule", str(spec), "--speeds", "1:2:0.5", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "lumped or beam" in err and len(err.strip().splitlines()) == 1


def test_band_mode_on_a_large_rotor_uses_a_reduced_band_model(tmp_path, capsys):
    """Feed pump (64 DOF, exact speed block r128): each band gets a reduced model with an error block."""
    out = tmp_path / "o"
    rc = main(["schedule", str(ROOT / "examples" / "feedpump.toml"), "--speeds", "4000:4200:200", "--unit", "rpm",
               "--band", "--band-order", "2", "--workers", "1", "--no-plot", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "band models: 1 reduced from 128 states to a speed block of 4 (2 kept poles + slope)" in text
    assert "full-model check: 400" in text
    d = json.loads((out / "band_4000_4200.json").read_text())
    bm, cert = d["result"]["band_model"], d["result"]["certificate"]
    assert bm["method"] == "reduced" and bm["structure"] == "r4 f9x7 r1 r1 r1 r1 r1"
    assert bm["sampled_error"] <= bm["error_bound"]
    # the 400 full-model plants stay inside the certificate (checked by the run; recorded here)
    assert d["result"]["sampled"]["robust"]["worst_contraction"] <= cert["convergence_rate"] <= 0.95
    assert d["result"]["sampled"]["robust"]["worst_ratio"] <= cert["performance_ratio"] <= 1.4


@pytest.mark.parametrize(("extra", "match"), [
    (["--band-order", "2"], "--band-order: only with --band"),
    (["--band", "--band-order", "300"], "--band-order 300: expected kept poles in 0..128"),
    (["--band-iter", "2"], "--band-iter: only with --band"),
    (["--band", "--band-iter", "-1"], "--band-iter -1: expected"),
])
def test_band_order_is_checked(tmp_path, capsys, extra, match):
    rc = main(["schedule", str(ROOT / "examples" / "feedpump.toml"), "--speeds", "4000:4200:200", "--unit", "rpm",
               *extra, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_speed_block_of_the_two_mass_example():
    from robustgain.aolc.spec import load_spec
    from robustgain.schedule import speed_block_size

    spec = load_spec(SPEC)
    assert speed_block_size(spec) == 4 == max(b.rows for b in spec.band_lft(1.0, 1.1).structure.blocks)


@pytest.mark.parametrize("speeds", [(), (1.2, 1.1), (1.0, 1.0), (0.0, 1.0)])
def test_api_refuses_a_bad_grid(speeds, tmp_path):
    from robustgain.errors import InputError

    with pytest.raises(InputError, match="speeds"):
        run_point_schedule(SPEC, speeds, tmp_path, show_progress=False)


def test_band_iter_closes_a_one_step_gap(tmp_path, capsys):
    """Feed pump, 1900-2100 rpm: the centre gain fails the band (mu_rate 1.005), 5 band D-K steps certify it."""
    spec = str(ROOT / "examples" / "feedpump.toml")
    base = ["schedule", spec, "--speeds", "1900:2100:200", "--unit", "rpm", "--band", "--workers", "1", "--no-plot"]
    rc = main([*base, "--out", str(tmp_path / "plain")])
    text = capsys.readouterr().out
    assert rc == 0 and "gap: no certified band covers (1900, 2100) rpm" in text
    rc = main([*base, "--band-iter", "5", "--out", str(tmp_path / "iter")])
    text = capsys.readouterr().out
    assert rc == 0 and "1 gain(s) cover the range: 1 band gain(s)" in text and "gap" not in text
    d = json.loads((tmp_path / "iter" / "band_1900_2100.json").read_text())
    assert d["result"]["method"] == "band D-K" and d["result"]["spec_met"]
    cert = d["result"]["certificate"]
    assert cert["convergence_rate"] <= 0.95 and cert["performance_ratio"] <= 1.4
    assert d["result"]["sampled"]["robust"]["worst_contraction"] <= cert["convergence_rate"]


def test_band_files_written_as_certified_and_logged_off_a_terminal(tmp_path, capsys):
    # off a terminal (pytest captures stderr) each finished band certificate is one stderr line, and its
    # file exists when the line is printed (written in completion order, not at the end)
    seen = []

    def on_entry(e):
        seen.append(sorted(p.name for p in tmp_path.glob("band_*.json")))

    sched = run_band_schedule(SPEC, parse_speeds(BAND_GRID), tmp_path, workers=1, show_progress=None,
                              on_entry=on_entry)
    err = capsys.readouterr().err
    bands = [e for e in sched.entries if e.low != e.high]
    assert bands and err.count("robustgain: band ") == len(bands)
    assert all(f"-> {e.file}" in err for e in bands)
    assert seen[0] == sorted(e.file for e in bands)  # all band files exist before the first entry is reported
