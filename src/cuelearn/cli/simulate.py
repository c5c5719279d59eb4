"""``cuelearn simulate``: JSON Lines in (stdin), one JSON line out per input line.

The request/response format is a fixed contract (see ``cuelearn.physics.io``).
A bad line gets ``{"id": ..., "error": "..."}`` on its own output line; the
other lines are still simulated and the exit status is 1.
"""

from __future__ import annotations

import json
import sys


def add_arguments(parser) -> None:
    parser.add_argument("--workers", type=int, default=0, metavar="N",
                        help="simulate the lines through simulate_batch on N threads (0: one by one)")
    parser.add_argument("--max-events", type=int, default=None, help="bound on events per shot (default 10000)")


def _parse_lines(lines):
    from cuelearn.physics.io import RequestError, parse_request
    for lineno, line in enumerate(lines, 1):
        text = line.strip()
        if not text:
            continue
        rid = None
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            yield None, {"id": None, "error": f"line {lineno} is not valid JSON ({exc.msg} at column {exc.colno})"}
            continue
        if isinstance(obj, dict):
            rid = obj.get("id")
        try:
            yield parse_request(obj), None
        except RequestError as exc:
            yield None, {"id": rid, "error": str(exc)}


def run(args) -> int:
    from cuelearn.cli.main import UserError
    from cuelearn.physics import DEFAULT_MAX_EVENTS, simulate
    from cuelearn.physics.io import response

    if args.workers < 0:
        raise UserError("--workers must be 0 or a positive number of threads")
    max_events = args.max_events if args.max_events is not None else DEFAULT_MAX_EVENTS
    if max_events <= 0:
        raise UserError("--max-events must be positive")
    items = list(_parse_lines(sys.stdin))
    outputs: list[dict | None] = [err for _, err in items]
    requests = [(k, req) for k, (req, _) in enumerate(items) if req is not None]
    if args.workers > 0:
        _run_batched(requests, outputs, args.workers, max_events)
    else:
        for k, req in requests:
            res = simulate(req.table, req.state, req.strike, models=req.models, max_events=max_events,
                           record=False, validate=False)
            outputs[k] = response(req.id, res)
    failed = False
    for out in outputs:
        failed |= "error" in out
        sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
    return 1 if failed else 0


def _run_batched(requests, outputs, workers: int, max_events: int) -> None:
    """Group requests that share a table, models and ball ids; one simulate_batch per group."""
    import numba
    import numpy as np

    from cuelearn.physics import BallState, simulate_batch
    from cuelearn.physics.io import response

    numba.set_num_threads(min(workers, numba.config.NUMBA_NUM_THREADS))
    groups: dict[tuple, list] = {}
    for k, req in requests:
        key = (req.table.name, req.models, req.state.ids)
        groups.setdefault(key, []).append((k, req))
    for (_, models, ids), members in groups.items():
        table = members[0][1].table
        states = BallState(ids, np.stack([r.state.pos for _, r in members]), np.stack([r.state.vel for _, r in members]),
                           np.stack([r.state.spin for _, r in members]), np.stack([r.state.motion for _, r in members]))
        strikes = np.zeros((len(members), 5))
        strike_ball = np.full(len(members), -1, dtype=np.int64)
        for b, (_, r) in enumerate(members):
            if r.strike is not None:
                strikes[b] = r.strike.as_array()
                strike_ball[b] = r.state.index(r.strike.ball)
        batch = simulate_batch(table, states, strikes, strike_ball, models=models, max_events=max_events,
                               validate=False)
        for b, (k, r) in enumerate(members):
            outputs[k] = response(r.id, batch.result(b))
