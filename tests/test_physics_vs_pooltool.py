"""Differential test against pooltool 0.6.0.

The reference outcomes in ``tests/data/diff_reference.jsonl`` were made by
pooltool itself from ``tests/data/diff_scenarios.jsonl`` (see
``tools/pooltool_reference/README.md``), so CI needs no pooltool. Every
scenario must agree: the same balls pocketed in the same pockets and every
final position within 1 micrometre (they agree to about 1e-9 m; a real
disagreement, a changed path, is millimetres or more).
"""

import json

import numpy as np
import pytest

from cuelearn.physics import simulate
from cuelearn.physics.io import parse_request, response

TOLERANCE_M = 1e-6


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
                     "ours": ours, "ref": ref, "strike": "strike" in sc})
    return rows


def test_reference_covers_the_required_scenarios(comparison):
    refs = [r["ref"] for r in comparison]
    assert len(refs) >= 250
    assert sum(any(b["pocket"] for b in r["balls"].values()) for r in refs) >= 50  # pots
    assert sum(r["cushion_hits"] > 0 for r in refs) >= 100  # cushion shots
    assert sum("spin" in r.get("tags", []) for r in comparison) >= 50
    assert {len(r["balls"]) for r in refs} >= {2, 3, 4}


def test_agrees_with_pooltool_on_pots_and_final_positions(comparison):
    worst = sorted(comparison, key=lambda r: -r["err"])[:3]
    print(f"worst position errors against pooltool 0.6.0 (m): {[(r['id'], r['err']) for r in worst]}")
    assert all(r["same_pots"] for r in comparison), [r["id"] for r in comparison if not r["same_pots"]]
    assert worst[0]["err"] <= TOLERANCE_M, worst[0]["id"]


def test_first_hit_and_cushion_counts_match_pooltool(comparison):
    # the reference records first_hit for strikes only (null without one; cuelearn
    # then reports the first ball the "cue" ball touches)
    struck = [r for r in comparison if r["strike"]]
    assert [r["id"] for r in struck if r["ours"]["first_hit"] != r["ref"]["first_hit"]] == []
    assert [r["id"] for r in comparison if r["ours"]["cushion_hits"] != r["ref"]["cushion_hits"]] == []
    # the same events (collisions, transitions, pockets), the strike excluded
    assert [r["id"] for r in comparison if r["ours"]["events"] != r["ref"]["events"]] == []
