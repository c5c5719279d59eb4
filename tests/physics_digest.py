"""Bit-exact digest of the simulator on fixed inputs (refactors must not move a bit).

For every scenario of ``bench/data/racked_200.jsonl`` and
``tests/data/diff_scenarios.jsonl`` it hashes what ``simulate`` returns (final
state, statistics, the whole event log) and what ``simulate_batch`` returns for
the same tables (final state and statistics). ``first_hit`` and the event
count are kept beside each hash in clear so a change of convention shows up
line by line. ``tests/test_physics_reference.py`` recomputes and compares;
regenerate the committed reference only for a deliberate change of results:

    PYTHONPATH=src python tests/physics_digest.py --write
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SOURCES = (ROOT / "bench/data/racked_200.jsonl", ROOT / "tests/data/diff_scenarios.jsonl")
REFERENCE = ROOT / "tests/data/physics_digest.json"


def _h(h, *arrays) -> None:
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())


def _state(h, st) -> None:
    h.update("|".join(st.ids).encode())
    _h(h, st.pos, st.vel, st.spin, st.motion, st.pocket)


def _result(h, res) -> None:
    _state(h, res.state)
    _h(h, np.array([res.n_events, res.cushion_hits, int(res.truncated)], dtype=np.int64),
       np.array([res.duration]), res.ball_cushion_hits.astype(np.int64))
    h.update(json.dumps(res.potted, sort_keys=True).encode())


def _load():
    from cuelearn.physics.io import parse_request

    out = []
    for path in SOURCES:
        for line in path.read_text().splitlines():
            if line.strip():
                out.append(parse_request(json.loads(line)))
    return out


def compute() -> dict:
    from cuelearn.physics import BallState, simulate, simulate_batch
    from cuelearn.physics.events import EV_BALL_BALL

    reqs = _load()
    single, batch = {}, {}
    for r in reqs:
        res = simulate(r.table, r.state, r.strike, models=r.models, record=True)
        h = hashlib.sha256()
        _result(h, res)
        ev = res.events
        _state(h, ev.initial)
        # the second row of post_state is defined for ball-ball events only
        bb = ev.kind == EV_BALL_BALL
        _h(h, ev.time, ev.kind, ev.ball, ev.other, ev.post_state[:, 0], ev.post_state[bb, 1])
        quiet = simulate(r.table, r.state, r.strike, models=r.models, record=False)
        _result(h, quiet)
        single[str(r.id)] = {"sha256": h.hexdigest(), "events": res.n_events, "first_hit": res.first_hit_id,
                             "first_hit_quiet": quiet.first_hit_id}
    groups: dict = {}
    for r in reqs:
        groups.setdefault((r.table.name, r.models, r.state.ids), []).append(r)
    for (_, models, ids), members in groups.items():
        states = BallState(ids, np.stack([r.state.pos for r in members]), np.stack([r.state.vel for r in members]),
                           np.stack([r.state.spin for r in members]), np.stack([r.state.motion for r in members]))
        strikes = np.zeros((len(members), 5))
        sb = np.full(len(members), -1, dtype=np.int64)
        for b, r in enumerate(members):
            if r.strike is not None:
                strikes[b] = r.strike.as_array()
                sb[b] = r.state.index(r.strike.ball)
        out = simulate_batch(members[0].table, states, strikes, sb, models=models)
        for b, r in enumerate(members):
            res = out.result(b)
            h = hashlib.sha256()
            _result(h, res)
            batch[str(r.id)] = {"sha256": h.hexdigest(), "events": res.n_events, "first_hit": res.first_hit_id}
    return {"simulate": single, "simulate_batch": batch}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="overwrite the committed reference")
    args = ap.parse_args()
    got = compute()
    if args.write:
        REFERENCE.write_text(json.dumps(got, indent=0, sort_keys=True) + "\n")
        print(f"wrote {REFERENCE}")
        return
    ref = json.loads(REFERENCE.read_text())
    bad = [(k, i) for k in ref for i in ref[k] if ref[k][i] != got[k].get(i)]
    print(f"{len(bad)} differences" + (f", first: {bad[:5]}" if bad else ""))


if __name__ == "__main__":
    main()
