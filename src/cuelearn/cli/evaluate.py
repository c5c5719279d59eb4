"""``cuelearn evaluate``: players on held-out layouts, with 95% confidence intervals.

    cuelearn evaluate SPEC [SPEC ...] --games N --seed S --layouts rack|random [--game G] [--json]

SPEC is a player spec of the one loader (``random``, ``expert:rank=1``,
``runs/NAME:greedy=true``; docs/players.md). Per-shot pot rate, white-potted
rate, no-hit rate, mean reward, shots and visits to clear the table, and
the games cleared in one visit and in two (from the rack: break-and-runs),
each with a 95% interval (game-level bootstrap), one column per spec. With ``--json``,
one object: ``{"players": [row, ...], "games", "seed", "layouts"}``, each
row with ``pot_rate``, ``white_potted_rate``, ``no_hit_rate``,
``mean_reward``, ``shots_to_clear``, ``cleared_rate``, ``visits_to_clear``,
``one_visit_clear_rate``, ``two_visit_clear_rate`` (each ``{"mean": ..,
"ci95": [lo, hi]}``), ``shots``, ``games``, ``player`` and ``settings``.

``--game nine-ball|eight-ball``: the player alone at the table on racks from
the break (``experiments.rule_games``): the same keys, ``pot_rate`` the
share of shots that pot a legal ball, ``one_visit_clear_rate`` the
break-and-run rate, plus ``foul_rate``; the JSON also carries ``game``.

``--ray ADDRESS`` plays the games as Ray tasks (``--ray-chunk`` games each) on
a cluster (docs/scale.md): the same output but for the timings, and one line
on stderr saying where it ran.
"""

from __future__ import annotations

import argparse

from .arguments import (add_game_argument, add_table_argument, check_count, check_game_without_ray,
                        check_table_without_ray, integer, player_spec_help, seed)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..game import LAYOUT_NAMES

    p.add_argument("players", nargs="+", metavar="SPEC", help=player_spec_help("player specs"))
    p.add_argument("--games", type=integer("--games"), default=32,
                   help="games per player, 1-100,000 (default 32; experiments.evaluate.MAX_GAMES)")
    p.add_argument("--seed", type=seed, default=0, help="evaluation seed, any integer 0..2^32-1 (default 0)")
    p.add_argument("--layouts", choices=LAYOUT_NAMES, default=None,
                   help="held-out random layouts (the paper's game's default) or the rack (the rule games: every "
                        "rack from the break)")
    p.add_argument("--max-shots", type=integer("--max-shots"), default=300, help="shot limit of a game (default 300)")
    p.add_argument("--rank", type=float, default=None,
                   help="skill spread in tournament-noise units, for every spec that does not set rank")
    p.add_argument("--greedy", action="store_true",
                   help="networks play their output (plus the rank's spread) without confidence noise")
    p.add_argument("--tables", type=integer("--tables"), default=16, help="tables played side by side, 1-1024 (default 16)")
    # the old spelling, still accepted (match and ladder say --tables for the same setting)
    p.add_argument("--num-envs", dest="tables", type=integer("--num-envs"), default=argparse.SUPPRESS,
                   help=argparse.SUPPRESS)
    add_table_argument(p, default=None, help="the table preset every player plans and plays on (default: each "
                                             "player's own; pool-7ft for the builtin players)")
    add_game_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-progress", action="store_true")
    from .ray_args import add_ray_arguments

    add_ray_arguments(p, chunk="games")


def run(args) -> int:
    import json

    from cuelearn.cli.main import UserError

    from ..agents import SpecError, load_player
    from ..experiments.evaluate import evaluate_player, format_table

    from ..experiments.evaluate import MAX_GAMES
    from .match import MAX_SHOTS

    check_count(args.games, 1, MAX_GAMES, "--games")
    check_count(args.max_shots, 1, MAX_SHOTS, "--max-shots")
    check_count(args.tables, 1, 1024, "--tables")
    if args.rank is not None and not 0 <= args.rank <= 1000:
        raise UserError(f"--rank must be in 0..1000, got {args.rank}")
    from .ray_args import check_ray_arguments

    check_ray_arguments(args)
    check_table_without_ray(args, default=None)
    check_game_without_ray(args)
    if args.game != "paper" and args.layouts == "random":
        raise UserError(f"{args.game} is evaluated from the rack (--layouts rack): its racks are seeded, "
                        "random layouts are the paper's game's")
    if args.layouts is None:
        args.layouts = "random" if args.game == "paper" else "rack"
    defaults = {"rank": args.rank, "greedy": True if args.greedy else None}
    try:
        players = [load_player(spec, defaults=defaults, table=args.table) for spec in args.players]
        for pl in players:
            pl.plays(args.game)
    except (SpecError, ValueError) as exc:
        raise UserError(str(exc)) from None
    progress = not (args.no_progress or args.json)
    if args.game != "paper":
        from ..experiments.rule_games import evaluate_rule_player

        results = [evaluate_rule_player(pl, args.game, games=args.games, seed=args.seed,
                                        table=args.table or "pool-7ft", max_shots=args.max_shots)
                   for pl in players]
    elif args.ray is not None:
        from .ray_args import ray_cluster, report

        with ray_cluster(args) as info:
            from ..experiments.evaluate import evaluate_on
            from ..scale.executor import RayExecutor

            executor = RayExecutor(info.cpus)
            results = evaluate_on(executor, players, args.players, defaults=defaults, games=args.games,
                                  seed=args.seed, layouts=args.layouts, max_shots=args.max_shots,
                                  num_envs=args.tables, chunk=args.ray_chunk, progress=progress)
            report("evaluate", info, executor.report())
    else:
        results = [evaluate_player(pl, games=args.games, seed=args.seed, layouts=args.layouts,
                                   max_shots=args.max_shots, num_envs=args.tables, progress=progress)
                   for pl in players]
    if args.json:
        print(json.dumps({"players": [r.to_json() for r in results], "games": args.games, "seed": args.seed,
                          "layouts": args.layouts, "game": args.game}, sort_keys=True))
    else:
        shots = sum(r.shots for r in results)
        seconds = sum(r.seconds for r in results)
        print(f"{len(results)} player(s), {args.games} {args.game} games each on {args.layouts} layouts (evaluation seed "
              f"{args.seed}), {shots} shots, {shots / max(seconds, 1e-9):.0f} shots/s")
        print(format_table(results))
    return 0
