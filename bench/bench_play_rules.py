"""``cuelearn play``'s rule games: how long the AI's shot takes on the server (its decision through
``rule_shot``, the physics with the event log, the rules, the 60 fps frames).

    PYTHONPATH=src .venv/bin/python bench/bench_play_rules.py [--opponent planner:rank=1] [--frames 3]
                                                              [--shots 12] [--json out.json]

Per game (nine-ball, eight-ball), ``--frames`` frames of ``--opponent`` against a scripted person
who fouls on purpose (a tap at nothing, the white put in a corner with ball in hand), so the AI
plays from every kind of table: ball in hand, open tables, its own visits. ``RulesSession.ai_shot``
is timed exactly as a connection runs it on the game thread.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opponent", default="planner:rank=1")
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--shots", type=int, default=12, help="shots of both sides a frame, at most")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from cuelearn.play.hub import Hub

    hub = Hub(tempfile.mkdtemp(prefix="bench-play-rules-"))
    out = {}
    try:
        for game in ("nine-ball", "eight-ball"):
            times = []
            for seed in range(args.frames):
                s = hub.new_game(args.opponent, seed=seed, player=f"bench{seed}", game=game)
                for _ in range(args.shots):
                    if s.over:
                        break
                    if s.turn == "ai":
                        t = time.perf_counter()
                        s.ai_shot()
                        times.append(time.perf_counter() - t)
                    else:
                        white = s.frame.balls["cue"]
                        cue = {"x": 0.1, "y": 0.1} if s.frame.ball_in_hand == "anywhere" else None
                        s.human_shot(0.05, -math.pi / 2 if (cue is None and white[1] > 0.3) else math.pi / 2,
                                     cue=cue)
            t = np.array(times)
            out[game] = {"shots": int(len(t)), "median_s": float(np.median(t)),
                         "p90_s": float(np.percentile(t, 90)), "max_s": float(t.max())}
            print(f"{game}: {args.opponent}'s shot, {len(t)} shots: median {np.median(t):.2f} s, "
                  f"90th percentile {np.percentile(t, 90):.2f} s, max {t.max():.2f} s")
    finally:
        hub.close()
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"opponent": args.opponent, "frames": args.frames, "games": out}, fh, indent=1)


if __name__ == "__main__":
    main()
