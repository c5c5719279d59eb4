"""Differential test against pooltool 0.6.0.

The reference outcomes in ``tests/data/diff_reference.jsonl`` were made by
pooltool itself from ``tests/data/diff_scenarios.jsonl`` (see
``tools/pooltool_reference/README.md``), so CI needs no pooltool. A scenario
agrees when the same balls are pocketed in the same pockets and every final
position is within 1 mm.
"""

import json

import numpy as np
import pytest

from cuelearn.physics import simulate
from cuelearn.physics.io import parse_request, response

TOLERANCE_M = 1e-3
REQUIRED_AGREEMENT = 0.98


def _load(path):
    with open(path) as fh:
        return [json.loads(line) for line in fh if line.strip()]


@pytest.fixture(scope="module")
def comparison(data_dir):
    scenarios = _load(data_dir / "diff_scenarios.jsonl")
    reference = {r["id"]: r for r in _load(data_dir / "diff_reference.jsonl")}
    rows = []
    for sc in scenarios:
        req = parse_request(sc)
        ours = response(req.id, simulate(req.table, req.state, req.strike, models=req.models, record=False))
        ref = reference[sc["id"]]
        same_pots = all(ours["balls"][b]["pocket"] == ref["balls"][b]["pocket"] for b in ref["balls"])
        err = max(np.hypot(ours["balls"][b]["x"] - ref["balls"][b]["x"], ours["balls"][b]["y"] - ref["balls"][b]["y"])
                  for b in ref["balls"])
        rows.append({"id": sc["id"], "tags": sc.get("tags", []), "same_pots": same_pots, "err": err,
                     "ours": ours, "ref": ref})
    return rows


def test_reference_covers_the_required_scenarios(comparison):
    refs = [r["ref"] for r in comparison]
    assert len(refs) >= 250
    assert sum(any(b["pocket"] for b in r["balls"].values()) for r in refs) >= 50  # pots
    assert sum(r["cushion_hits"] > 0 for r in refs) >= 100  # cushion shots
    assert sum("spin" in r.get("tags", []) for r in comparison) >= 50
    assert {len(r["balls"]) for r in refs} >= {2, 3, 4}


def test_agrees_with_pooltool_on_pots_and_final_positions(comparison):
    agree = [r["same_pots"] and r["err"] <= TOLERANCE_M for r in comparison]
    rate = float(np.mean(agree))
    worst = sorted(comparison, key=lambda r: -r["err"])[:3]
    print(f"agreement with pooltool 0.6.0: {sum(agree)}/{len(agree)} = {rate:.1%}; "
          f"worst position errors (m): {[round(r['err'], 6) for r in worst]}")
    assert rate >= REQUIRED_AGREEMENT


def test_first_hit_and_cushion_counts_match_pooltool(comparison):
    close = [r for r in comparison if r["same_pots"] and r["err"] <= TOLERANCE_M]
    first = np.mean([r["ours"]["first_hit"] == r["ref"]["first_hit"] for r in close])
    cushions = np.mean([r["ours"]["cushion_hits"] == r["ref"]["cushion_hits"] for r in close])
    events = np.mean([r["ours"]["events"] == r["ref"]["events"] for r in close])
    assert first >= 0.99
    assert cushions >= 0.95
    assert events >= 0.95  # same events (collisions, transitions, pockets), the strike excluded
