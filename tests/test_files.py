"""Atomic output files (robustgain.files)."""

from __future__ import annotations

import os
import sys

import pytest

from robustgain import files
from robustgain.files import atomic_write, atomic_write_json


def test_atomic_write_usual_permissions_and_no_leftovers(tmp_path):
    old = os.umask(0o027)
    try:
        p = atomic_write_json(tmp_path / "sub" / "r.json", {"x": float("inf"), "y": 1 + 2j})
    finally:
        os.umask(old)
    assert p.read_text() == '{\n  "x": "inf",\n  "y": {\n    "real": 1.0,\n    "imag": 2.0\n  }\n}\n'
    assert p.stat().st_mode & 0o777 == 0o640
    assert [q.name for q in p.parent.iterdir()] == ["r.json"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path):
    p = tmp_path / "r.json"
    p.write_text("old")

    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(p, write)
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["r.json"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_umask_is_read_without_changing_it(monkeypatch):
    # os.umask(0) then restore leaves a window in which other threads create world-writable files
    old = os.umask(0o022)
    os.umask(old)

    def forbidden(mask):
        raise AssertionError("the process umask was changed")

    monkeypatch.setattr(files.os, "umask", forbidden)
    assert files._umask() == old


def test_strict_json_one_encoding_for_real_and_complex(tmp_path):
    import json
    import math

    import numpy as np

    from robustgain.files import complex_from_json, dumps_json, float_from_json

    nan, inf = float("nan"), float("inf")
    obj = {"real": [1.0, nan, inf, -inf], "scalar": np.float64(nan),
           "array": np.array([[1.0, inf], [nan, -inf]]),
           "complex": np.array([complex(1, nan), complex(inf, -inf)]), "z": complex(nan, 2.0), "none": None}
    text = dumps_json(obj)
    # strict JSON: a parser that refuses NaN/Infinity literals reads it
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard literal {c}"))
    assert data["real"] == [1.0, "nan", "inf", "-inf"]
    assert data["scalar"] == "nan"
    assert data["array"] == [[1.0, "inf"], ["nan", "-inf"]]
    assert data["complex"] == {"real": [1.0, "inf"], "imag": ["nan", "-inf"]}
    assert data["z"] == {"real": "nan", "imag": 2.0}
    assert data["none"] is None  # null means absent, never NaN
    back = complex_from_json(data["complex"])
    assert back[0].real == 1.0 and math.isnan(back[0].imag) and back[1] == complex(inf, -inf)
    assert [float_from_json(v) for v in data["real"][2:]] == [inf, -inf]
    assert math.isnan(float_from_json(data["real"][1])) and math.isnan(float_from_json(None))
    with pytest.raises(ValueError, match="'nan', 'inf', '-inf'"):
        float_from_json("infinity")
    p = atomic_write_json(tmp_path / "r.json", obj)
    assert json.loads(p.read_text()) == data


def test_dumps_json_refuses_what_to_jsonable_cannot_encode():
    from robustgain.files import dumps_json

    # to_jsonable leaves unknown objects alone; json then refuses them rather than writing garbage
    with pytest.raises(TypeError):
        dumps_json({"x": object()})


def test_shipped_examples_and_the_examples_command(tmp_path, capsys, monkeypatch):
    import tomllib

    from robustgain.cli import main
    from robustgain.errors import InputError
    from robustgain.files import example_names, example_path

    names = example_names()
    assert {"two_mass.toml", "feedpump.toml", "feedpump_rotor.toml", "ab13md.npy"} <= set(names)
    assert example_path("two_mass") == example_path("two_mass.toml")
    tomllib.loads(example_path("two_mass.toml").read_text())  # a real file with the spec
    with pytest.raises(InputError, match=r"two_mass\.toml"):
        example_path("nope")
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    assert all(n in out for n in names) and "ab13md.npy" in out and "(6, 6)" in out
    monkeypatch.chdir(tmp_path)
    assert main(["examples", "copy", "feedpump"]) == 0  # with the rotor file it names
    assert (tmp_path / "feedpump.toml").read_bytes() == example_path("feedpump.toml").read_bytes()
    assert (tmp_path / "feedpump_rotor.toml").is_file()
    capsys.readouterr()
    assert main(["examples", "copy", "two_mass.toml", "sub/mine.toml"]) == 0
    assert (tmp_path / "sub" / "mine.toml").read_text() == example_path("two_mass.toml").read_text()
    capsys.readouterr()
    assert main(["examples", "copy", "two_mass.toml", "sub/mine.toml"]) == 2  # exists: refused, one line
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0]
    assert main(["examples", "copy", "two_mass.toml", "sub/mine.toml", "--force"]) == 0
    assert main(["examples", "copy", "nothing"]) == 2
