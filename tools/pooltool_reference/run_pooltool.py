"""Run cuelearn `simulate` scenarios through pooltool 0.6.0 (the reference simulator).

This script is NOT part of cuelearn and must only be run from the separate
pooltool virtual environment (see README.md in this folder):

    HOME=$(mktemp -d) /work/.venv-pooltool/bin/python \
        tools/pooltool_reference/run_pooltool.py --in tests/data/diff_scenarios.jsonl \
        --out tests/data/diff_reference.jsonl

Input: one scenario per line (the cuelearn `simulate` JSON-lines contract):

    {"id": "s1", "table": "pool-7ft",
     "models": {"ball_ball": "frictionless-elastic" | "frictional-inelastic",
                "cushion": "han-2005"},
     "balls": {"cue": {"x": 0.5, "y": 0.4, "vx": 0, "vy": 0, "wx": 0, "wy": 0, "wz": 0},
               "1": {"x": 0.5, "y": 1.5}},
     "strike": {"ball": "cue", "V0": 2.0, "phi": 90.0, "theta": 0.0, "a": 0.0, "b": 0.0}}

Output: one result per line, in input order:

    {"id": "s1",
     "balls": {"cue": {"x": ..., "y": ..., "pocket": null}, "1": {..., "pocket": "rt"}},
     "events": N, "duration": T, "first_hit": "1" | null, "cushion_hits": K,
     "truncated": false,
     "pooltool": {"events_total": len(system.events), "by_type": {type: count}}}

with `"ms"` (wall milliseconds spent in `pt.simulate`) added when `--time` is given.

Definitions (see also README.md):

* ``events`` counts ball-ball, ball-linear-cushion, ball-circular-cushion,
  ball-pocket and motion-transition events; the stick-ball strike and pooltool's
  null events are not counted.
* ``duration`` is the time of the last counted event (0.0 when there is none).
* ``first_hit`` is the other ball of the first ball-ball event involving
  ``strike.ball`` (null without a strike).
* ``cushion_hits`` counts linear + circular cushion events over all balls.
* A potted ball is reported at its pocket centre (pooltool's CanonicalBallPocket).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from typing import Any, Iterable, TextIO

import attrs
import numpy as np
import pooltool as pt
import pooltool.constants as const
from pooltool.events import EventType
from pooltool.physics.engine import PhysicsEngine
from pooltool.physics.resolve.ball_ball.frictional_inelastic import FrictionalInelastic
from pooltool.physics.resolve.ball_ball.frictionless_elastic import FrictionlessElastic
from pooltool.physics.resolve.ball_cushion.han_2005 import (
    Han2005Circular,
    Han2005Linear,
)
from pooltool.physics.resolve.resolver import default_resolver

#: Event types that the `events` field counts.
COUNTED = {
    EventType.BALL_BALL,
    EventType.BALL_LINEAR_CUSHION,
    EventType.BALL_CIRCULAR_CUSHION,
    EventType.BALL_POCKET,
    EventType.SLIDING_ROLLING,
    EventType.ROLLING_SPINNING,
    EventType.ROLLING_STATIONARY,
    EventType.SPINNING_STATIONARY,
}
CUSHION = {EventType.BALL_LINEAR_CUSHION, EventType.BALL_CIRCULAR_CUSHION}

#: Model names used by the scenario contract -> pooltool strategy factories.
BALL_BALL_MODELS = {
    "frictionless-elastic": FrictionlessElastic,
    # FrictionalInelastic() defaults to AlciatoreBallBallFriction(a=0.009951, b=0.108, c=1.088)
    "frictional-inelastic": FrictionalInelastic,
}
CUSHION_MODELS = {"han-2005": (Han2005Linear, Han2005Circular)}
DEFAULT_MODELS = {"ball_ball": "frictional-inelastic", "cushion": "han-2005"}

_ENGINES: dict[tuple[str, str], PhysicsEngine] = {}


def make_engine(ball_ball: str, cushion: str) -> PhysicsEngine:
    """A PhysicsEngine with the requested ball-ball and cushion models.

    Everything else (pocket, stick-ball InstantaneousPoint, transitions) is taken
    from pooltool's built-in ``default_resolver()`` -- deliberately not
    ``Resolver.default()``, which would read ``~/.config/pooltool``.
    """
    key = (ball_ball, cushion)
    if key not in _ENGINES:
        linear, circular = CUSHION_MODELS[cushion]
        resolver = attrs.evolve(
            default_resolver(),
            ball_ball=BALL_BALL_MODELS[ball_ball](),
            ball_linear_cushion=linear(),
            ball_circular_cushion=circular(),
        )
        _ENGINES[key] = PhysicsEngine(resolver=resolver)
    return _ENGINES[key]


def build_system(scn: dict[str, Any]) -> tuple[pt.System, PhysicsEngine]:
    """Build the pooltool System (and engine) described by one scenario.

    Balls are inserted in the scenario's key order (pooltool's tie-breaking and
    pair enumeration follow dict order). A ball with any nonzero velocity or spin
    starts SLIDING, others STATIONARY. Without a strike the cue has V0 = 0, so no
    stick-ball event happens.
    """
    if scn.get("table", "pool-7ft") != "pool-7ft":
        raise ValueError(f"unsupported table {scn.get('table')!r}")
    models = {**DEFAULT_MODELS, **(scn.get("models") or {})}
    engine = make_engine(models["ball_ball"], models["cushion"])

    balls = {}
    for bid, spec in scn["balls"].items():
        ball = pt.Ball.create(bid, xy=(float(spec["x"]), float(spec["y"])))
        R = ball.params.R
        v = [float(spec.get("vx", 0.0)), float(spec.get("vy", 0.0)), 0.0]
        w = [float(spec.get(k, 0.0)) for k in ("wx", "wy", "wz")]
        rvw = np.array([[float(spec["x"]), float(spec["y"]), R], v, w], dtype=np.float64)
        moving = bool(np.any(rvw[1:] != 0.0))
        ball.state = pt.objects.BallState(
            rvw, const.sliding if moving else const.stationary, 0.0
        )
        balls[bid] = ball

    strike = scn.get("strike")
    if strike:
        cue = pt.Cue(cue_ball_id=strike["ball"])
        # Always set every field: pt.Cue's defaults include b = 0.25 and V0 = 2.
        cue.set_state(
            V0=float(strike["V0"]),
            phi=float(strike.get("phi", 0.0)),
            theta=float(strike.get("theta", 0.0)),
            a=float(strike.get("a", 0.0)),
            b=float(strike.get("b", 0.0)),
        )
    else:
        cue_id = "cue" if "cue" in balls else next(iter(balls))
        cue = pt.Cue(cue_ball_id=cue_id)
        cue.set_state(V0=0.0, phi=0.0, theta=0.0, a=0.0, b=0.0)

    system = pt.System(cue=cue, table=pt.Table.default(), balls=balls)
    return system, engine


def summarize(scn: dict[str, Any], system: pt.System, max_events: int) -> dict[str, Any]:
    """Reduce a simulated System to one output record of the contract."""
    pocket_of: dict[str, str] = {}
    by_type: Counter[str] = Counter()
    counted_times: list[float] = []
    cushion_hits = 0
    first_hit = None
    strike = scn.get("strike")
    striker = strike["ball"] if strike else None

    for event in system.events:
        et = event.event_type
        by_type[str(et.value)] += 1
        if et in COUNTED:
            counted_times.append(float(event.time))
        if et in CUSHION:
            cushion_hits += 1
        if et == EventType.BALL_POCKET:
            pocket_of[event.ids[0]] = event.ids[1]
        if et == EventType.BALL_BALL and first_hit is None and striker in event.ids:
            a, b = event.ids
            first_hit = b if a == striker else a

    balls_out = {}
    for bid in scn["balls"]:
        ball = system.balls[bid]
        pocket = pocket_of.get(bid)
        if pocket is not None:
            p = system.table.pockets[pocket]
            x, y = float(p.a), float(p.b)
        else:
            x, y = float(ball.state.rvw[0, 0]), float(ball.state.rvw[0, 1])
        balls_out[bid] = {"x": x, "y": y, "pocket": pocket}

    # pooltool stops (and freezes the balls) after max_events + 2 resolved events;
    # events = [initial null] + resolved + [final null].
    resolved = len(system.events) - 2
    truncated = bool(max_events > 0 and resolved >= max_events + 2)

    return {
        "id": scn["id"],
        "balls": balls_out,
        "events": len(counted_times),
        "duration": max(counted_times) if counted_times else 0.0,
        "first_hit": first_hit,
        "cushion_hits": cushion_hits,
        "truncated": truncated,
        "pooltool": {"events_total": len(system.events), "by_type": dict(sorted(by_type.items()))},
    }


def run_one(scn: dict[str, Any], max_events: int = 0, timed: bool = False) -> dict[str, Any]:
    """Simulate one scenario with pooltool and return its output record."""
    system, engine = build_system(scn)
    t0 = time.perf_counter()
    system = pt.simulate(system, engine=engine, max_events=max_events)
    ms = (time.perf_counter() - t0) * 1e3
    out = summarize(scn, system, max_events)
    if timed:
        out["ms"] = round(ms, 4)
    return out


def read_scenarios(stream: TextIO) -> Iterable[dict[str, Any]]:
    for line in stream:
        line = line.strip()
        if line:
            yield json.loads(line)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--in", dest="inp", help="scenario JSONL (default: stdin)")
    ap.add_argument("--out", help="output JSONL (default: stdout)")
    ap.add_argument("--time", action="store_true", help='add "ms": wall ms of pt.simulate')
    ap.add_argument(
        "--max-events", type=int, default=0, help="pooltool max_events (0 = no limit)"
    )
    ap.add_argument("--quiet", action="store_true", help="do not print the engines to stderr")
    args = ap.parse_args(argv)

    src = open(args.inp) if args.inp else sys.stdin
    scenarios = list(read_scenarios(src))
    if args.inp:
        src.close()

    if not args.quiet:
        print(f"pooltool {pt.__version__}", file=sys.stderr)
        for bb in BALL_BALL_MODELS:
            print(f"engine[{bb}, han-2005] = {make_engine(bb, 'han-2005')}", file=sys.stderr)

    if args.time and scenarios:
        # Warm-up: make sure every numba function is loaded/compiled before timing.
        for scn in scenarios[: min(3, len(scenarios))]:
            run_one(scn, args.max_events)

    dst = open(args.out, "w") if args.out else sys.stdout
    try:
        for i, scn in enumerate(scenarios):
            rec = run_one(scn, args.max_events, timed=args.time)
            dst.write(json.dumps(rec) + "\n")
            if not args.quiet and (i + 1) % 50 == 0:
                print(f"  {i + 1}/{len(scenarios)}", file=sys.stderr)
    finally:
        if args.out:
            dst.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
