"""The spec examples in docs/spec.md load, and the synthesis succeeds on them (the docs stay true)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from robustgain.aolc import synthesize
from robustgain.aolc.spec import load_spec

DOC = Path("docs/spec.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```toml\n(.*?)```", DOC, flags=re.S)


def test_doc_has_one_example_per_plant_kind():
    kinds = {re.search(r'kind = "(\w+)"', b).group(1) for b in BLOCKS}
    assert kinds == {"lumped", "beam", "state_space", "influence", "structural", "ross"}


@pytest.mark.parametrize("text", BLOCKS, ids=lambda b: re.search(r'kind = "(\w+)"', b).group(1))
def test_doc_example_loads_and_synthesizes(text, tmp_path):
    # the beam example names its rotor file relative to the spec: copy it next to the spec
    if "rotor_file" in text:
        shutil.copy("examples/feedpump_rotor.toml", tmp_path / "feedpump_rotor.toml")
    if 'kind = "ross"' in text:
        pytest.importorskip("ross", reason="the ross kind needs robustgain[ross]")
        shutil.copy("examples/ross_amb_rotor.toml", tmp_path / "ross_amb_rotor.toml")
    path = tmp_path / "doc.toml"
    path.write_text(text, encoding="utf-8")
    spec = load_spec(path)
    res = synthesize(spec.lft, spec.eps, spec.ratio)
    assert res.spec_met


@pytest.mark.parametrize("doc", ["README.md", "docs/schedule.md"])
def test_python_snippets_run(doc):
    text = Path(doc).read_text(encoding="utf-8")
    snippets = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert snippets
    for code in snippets:
        exec(compile(code, doc, "exec"), {})
