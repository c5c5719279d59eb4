"""The project's numbers stay put: short runs of each preset, trained and
evaluated through the command line, equal the recorded reference bit for bit
(weights, per-shot and per-game logs, evaluation). A change that alters any
number on purpose re-records ``tests/data/reference_runs.json`` with
``tools/record_reference_runs.py`` in a commit of its own."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("record_reference_runs", ROOT / "tools" / "record_reference_runs.py")
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)

REFERENCE = json.loads(ref.REFERENCE.read_text())


@pytest.mark.parametrize("name,train_args", ref.CASES, ids=[c[0] for c in ref.CASES])
def test_reference_run_is_unchanged(name, train_args, tmp_path):
    got = ref.run_case(name, train_args, tmp_path)
    want = REFERENCE[name]
    assert got["evaluation"] == want["evaluation"]
    assert got == want
