"""``cuelearn evaluate``: a player on held-out layouts, with 95% confidence intervals.

    cuelearn evaluate RUN_OR_WEIGHTS|random|expert --games N --seed S --layouts rack|random [--json]

Per-shot pot rate, white-potted rate, no-hit rate, mean reward, and shots to
clear the table, each with a 95% interval (game-level bootstrap). With
``--json``, one object: ``pot_rate``, ``white_potted_rate``, ``no_hit_rate``,
``mean_reward``, ``shots_to_clear``, ``shots`` (and ``cleared_rate``, ``games``),
each metric ``{"mean": .., "ci95": [lo, hi]}``.
"""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("player", help="a run folder or weights file, or 'random' or 'expert'")
    p.add_argument("--games", type=int, default=32, help="games to play (default 32)")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed, 0-999 (default 0)")
    p.add_argument("--layouts", choices=("random", "rack"), default="random",
                   help="held-out random layouts (default) or the rack")
    p.add_argument("--max-shots", type=int, default=300, help="shot limit of a game (default 300)")
    p.add_argument("--rank", type=float, default=None, help="skill spread override, tournament-noise units")
    p.add_argument("--greedy", action="store_true",
                   help="a network plays its output (plus its rank's spread) without confidence noise")
    p.add_argument("--num-envs", type=int, default=16, help="tables played side by side (default 16)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    import json

    from cuelearn.cli.main import UserError

    from ..experiments.evaluate import evaluate_player, format_table, make_player

    if args.games < 1:
        raise UserError(f"--games must be at least 1, got {args.games}")
    if not 0 <= args.seed < 1000:
        raise UserError(f"--seed must be in 0..999, got {args.seed}")
    if args.max_shots < 1:
        raise UserError(f"--max-shots must be at least 1, got {args.max_shots}")
    if args.rank is not None and not args.rank >= 0:
        raise UserError(f"--rank must be >= 0, got {args.rank}")
    try:
        player, st = make_player(args.player, rank=args.rank, greedy=args.greedy)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    res = evaluate_player(player, games=args.games, seed=args.seed, layouts=args.layouts,
                          observation=st["observation"], action=st["action"], table=st.get("table", "pool-7ft"),
                          max_shots=args.max_shots, max_speed=st.get("max_speed", 6.0), num_envs=args.num_envs,
                          progress=not (args.no_progress or args.json), settings=st)
    if args.json:
        print(json.dumps(res.to_json(), sort_keys=True))
    else:
        print(f"{args.player}: {res.metrics and len(res.games['shots'])} games on {args.layouts} layouts "
              f"(evaluation seed {args.seed}), {res.shots} shots, {res.shots / max(res.seconds, 1e-9):.0f} shots/s")
        print(format_table([res]))
    return 0
