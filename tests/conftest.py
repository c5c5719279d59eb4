"""Shared test helpers."""

import os
from pathlib import Path

# The suite runs in two workers on two cores. numba's OpenMP threads
# spin-wait between parallel calls and starve the other worker (several
# times slower, docs/benchmarks.md "Contention"); passive waiting avoids it.
# Read when the OpenMP runtime starts, i.e. at the first parallel call, after this.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA
