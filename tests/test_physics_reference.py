"""Every bit of the simulator's output on fixed inputs equals the committed reference.

The reference (``tests/data/physics_digest.json``) was recorded before the
resolver refactor; see ``tests/physics_digest.py``.
"""

import json

from physics_digest import REFERENCE, compute


def test_simulate_and_simulate_batch_are_bit_identical_to_the_reference():
    ref = json.loads(REFERENCE.read_text())
    got = compute()
    for kind in ("simulate", "simulate_batch"):
        assert set(got[kind]) == set(ref[kind])
        diff = sorted(i for i in ref[kind] if got[kind][i] != ref[kind][i])
        assert not diff, f"{kind}: {len(diff)} scenarios differ from the reference, e.g. {diff[:5]}: " \
                         f"{[(got[kind][i], ref[kind][i]) for i in diff[:2]]}"
