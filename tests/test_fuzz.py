"""The bounded fuzz (tools/fuzz.py): hostile simulate lines, damaged run
folders, SIGKILL during training and during a learning player node: zero
tracebacks, zero silent wrong answers, zero lost rows."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("fuzz", ROOT / "tools" / "fuzz.py")
fuzz = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz)


def test_the_bounded_fuzz_finds_nothing(capsys):
    assert fuzz.main(["--lines", "300", "--folders", "6", "--kills", "1", "--node-kills", "1", "--seed", "2"]) == 0, \
        capsys.readouterr().out
