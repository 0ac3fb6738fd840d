"""Every JSON file the command line writes is strict JSON and validates against its shipped JSON Schema.

Small cases of each command (two-mass spec, AB13MD matrix, the AAC disk, the Lee-Ha rotor); the
bench's output is validated in tests/test_bench.py, which runs it anyway. The schemas name the core
fields and allow additional ones, so a new field is not an error, a missing or mistyped core field is.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robustgain.cli import main
from robustgain.files import example_path, load_schema, schema_names, validate_json

jsonschema = pytest.importorskip("jsonschema")


def _strict(text: str):
    """Parse JSON, refusing the non-standard NaN / Infinity literals."""
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON literal {c}"))


def _check(path_or_text: Path | str, schema: str):
    text = path_or_text.read_text(encoding="utf-8") if isinstance(path_or_text, Path) else path_or_text
    data = _strict(text)
    validate_json(data, schema)
    return data


def _run(capsys, argv: list[str]) -> str:
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def test_every_schema_is_a_valid_draft_2020_12_schema():
    names = schema_names()
    assert {"synthesize", "analyze", "compare", "mu", "schedule_index", "schedule_point", "schedule_band",
            "schedule_probe", "aac_map", "aac_simulate", "aac_verify", "fslq_design", "fslq_response",
            "fslq_verify", "fslq_compare", "bench", "common"} <= set(names)
    for n in names:
        s = load_schema(n)
        assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        assert s["$id"].endswith(f"/{n}.schema.json")
        jsonschema.Draft202012Validator.check_schema(s)


def test_aolc_commands(tmp_path, capsys):
    spec = str(example_path("two_mass.toml"))
    syn, ana, cmp_ = tmp_path / "syn.json", tmp_path / "ana.json", tmp_path / "cmp.json"
    _run(capsys, ["synthesize", spec, "--output", str(syn)])
    d = _check(syn, "synthesize")
    # the nominal gain of the two-mass example is not certified for J_n/J_opt: 'inf', not a bare Infinity
    assert d["nominal"]["performance_ratio"] == "inf"
    _run(capsys, ["analyze", spec, "--gain", str(syn), "--output", str(ana)])
    _check(ana, "analyze")
    _run(capsys, ["compare", spec, "--gain", str(syn), "--samples", "40", "--seed", "1", "--output", str(cmp_)])
    _check(cmp_, "compare")
    # a core field missing or of the wrong type is refused
    bad = _strict(syn.read_text())
    del bad["gain"]
    with pytest.raises(jsonschema.ValidationError, match="gain"):
        validate_json(bad, "synthesize")
    bad = _strict(syn.read_text())
    bad["certificate"]["convergence_rate"] = "fast"
    with pytest.raises(jsonschema.ValidationError):
        validate_json(bad, "synthesize")
    # additional fields (other commands add some over time) are allowed
    extra = {**_strict(syn.read_text()), "new_field": [1, 2]}
    validate_json(extra, "synthesize")


def test_mu_json(tmp_path, capsys):
    ab = str(example_path("ab13md.npy"))
    d = _check(_run(capsys, ["mu", ab, "--blocks", "r1 r1 f2 c1 c1", "--json"]), "mu")
    assert "upper" in d and "points" not in d
    _check(_run(capsys, ["mu", ab, "--blocks", "r1 r1 f2 c1 c1", "--json", "--scalings"]), "mu")
    M = np.load(ab)
    f = tmp_path / "stack.npy"
    np.save(f, np.stack([M, 0.5 * M]))
    d = _check(_run(capsys, ["mu", str(f), "--blocks", "r1 r1 f2 c1 c1", "--json", "--freqs", "1,2"]), "mu")
    assert len(d["points"]) == 2
    with pytest.raises(jsonschema.ValidationError):  # neither a single result nor a stack
        validate_json({k: v for k, v in d.items() if k != "points"}, "mu")


def test_schedule_files(tmp_path, capsys):
    spec = str(example_path("two_mass.toml"))
    out = tmp_path / "point"
    _run(capsys, ["schedule", spec, "--speeds", "1.0:1.1:0.1", "--out", str(out), "--no-plot", "--workers", "1"])
    idx = _check(out / "index.json", "schedule_index")
    assert idx["mode"] == "point" and len(idx["entries"]) == 2
    for e in idx["entries"]:
        _check(out / e["file"], "schedule_point")
    out = tmp_path / "band"
    _run(capsys, ["schedule", spec, "--speeds", "1.0:1.1:0.1", "--band", "--out", str(out), "--no-plot",
                  "--workers", "1"])
    idx = _check(out / "index.json", "schedule_index")
    assert idx["mode"] == "band"
    kinds = {"band": "schedule_band", "point": "schedule_point"}
    for e in idx["entries"]:
        d = _check(out / e["file"], kinds["band" if e["file"].startswith("band_") else "point"])
        assert d["kind"] in kinds
    probes = sorted((out / "probes").glob("*.json")) if (out / "probes").is_dir() else []
    for p in probes:
        _check(p, "schedule_probe")


def test_aac_outputs(tmp_path, capsys):
    spec = str(example_path("aac_disk.toml"))
    for action, schema, extra in (("map", "aac_map", ["--points", "5"]), ("simulate", "aac_simulate", []),
                                  ("verify", "aac_verify", ["--samples", "5", "--seed", "1", "--no-map"])):
        out = tmp_path / f"{action}.json"
        _run(capsys, ["aac", action, spec, "--output", str(out), *extra])
        _check(out, schema)
        _check(_run(capsys, ["aac", action, spec, "--json", *extra]), schema)


def test_fslq_outputs(tmp_path, capsys):
    spec = str(example_path("lee_ha_rotor.toml"))
    for action, schema, extra in (("design", "fslq_design", []), ("response", "fslq_response", ["--points", "20"]),
                                  ("verify", "fslq_verify", ["--samples", "5", "--seed", "1", "--no-schedule"]),
                                  ("compare", "fslq_compare", [])):
        out = tmp_path / f"{action}.json"
        _run(capsys, ["fslq", action, spec, "--output", str(out), *extra])
        d = _check(out, schema)
        if action == "compare":
            # printed values the paper does not give are "nan" strings, not bare NaN (invalid JSON)
            assert all(not isinstance(v, float) or np.isfinite(v) for r in d["rows"] for v in r.values())
