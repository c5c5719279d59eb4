"""``cuelearn ladder``: a round robin of matches and an Elo ladder with intervals.

    cuelearn ladder SPEC SPEC [SPEC ...] --frames-per-pair N --seed S --out DIR [--workers W] [--json]

Every pair of players plays ``--frames-per-pair`` frames; Elo by a
maximum-likelihood Bradley-Terry fit (draws as half points), anchored at
``random`` = 0 when it plays (else the first spec), 95% intervals by
bootstrap over frames (docs/ladder.md). Results of finished frames are saved
in DIR as they come: killed and run again with the same arguments, the
ladder continues and ends with the table of an uninterrupted run. Writes
``DIR/ladder.json`` and ``DIR/ladder.png``; ``--json`` prints ladder.json's object.
``--ray ADDRESS`` plays chunks of frames as Ray tasks on a cluster
(docs/scale.md); this process appends them to DIR as they come back, so the
same resume works, and the ladder is the same.

``--game nine-ball|eight-ball``: every pair plays frames of that game under
the WPA rules (``experiments.rule_games.frame_records``: frame k broken by
the pair's first player when k is even), Elo from the frames won (a frame
without a result within ``--max-shots`` counts half); the same results log,
lock and CRC, ``game`` among DIR's arguments. A player that does not play
the game is refused before a frame is played; ``--ray`` plays the paper's
game only.
"""

from __future__ import annotations

import argparse

from .arguments import (add_game_argument, add_table_argument, check_count, check_game_without_ray, integer,
                        player_spec_help, seed)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("players", nargs="+", metavar="SPEC", help=player_spec_help("player specs (at least two)"))
    p.add_argument("--frames-per-pair", type=integer("--frames-per-pair"), default=200,
                   help="frames each pair plays, 1-100,000 (default 200; experiments.match.MAX_FRAMES)")
    p.add_argument("--seed", type=seed, default=0, help="the ladder's seed, 0..2^32-1 (default 0)")
    p.add_argument("--out", required=True, help="folder of the ladder's results, ladder.json and ladder.png")
    p.add_argument("--workers", type=integer("--workers"), default=1, help="processes playing pairs (default 1; same results)")
    p.add_argument("--schedule", default="all",
                   help="pairs that play: all (a round robin, default) or nearest:K (each spec against the K after "
                        "it; list the specs weakest first)")
    p.add_argument("--tables", type=integer("--tables"), default=16, help="frames played side by side in a match (default 16)")
    add_table_argument(p)
    add_game_argument(p)
    p.add_argument("--max-shots", type=integer("--max-shots"), default=300, help="shots of both players that end a frame (default 300)")
    p.add_argument("--json", action="store_true", help="print ladder.json's object")
    p.add_argument("--no-progress", action="store_true")
    from .ray_args import add_ray_arguments

    add_ray_arguments(p, chunk="frames")


def run(args) -> int:
    import json
    from functools import partial

    from cuelearn.cli.main import UserError

    from ..agents import load_player
    from ..experiments.ladder import run_ladder
    from .match import check_common, load_all

    from .ray_args import check_ray_arguments

    check_common(args)
    check_ray_arguments(args)
    check_game_without_ray(args)
    if args.ray is not None and args.workers != 1:
        raise UserError("--workers is for this machine's processes; with --ray the cluster's CPUs play")
    if len(args.players) < 2:
        raise UserError(f"a ladder needs at least two players, got {len(args.players)}")
    from ..agents import SpecError
    from ..agents.loader import canonical_spec

    try:
        forms = [canonical_spec(s) for s in args.players]
    except SpecError as exc:
        raise UserError(str(exc)) from None
    for k, form in enumerate(forms):
        if form in forms[:k]:
            first = args.players[forms.index(form)]
            raise UserError(f"a player appears twice in the ladder ({first!r} and {args.players[k]!r} are the same "
                            "player)" if first != args.players[k] else f"player spec {first!r} appears twice in the "
                            "ladder")
    from ..experiments.match import MAX_FRAMES

    check_count(args.frames_per_pair, 1, MAX_FRAMES, "--frames-per-pair")
    check_count(args.workers, 1, 64, "--workers")
    loaded = load_all(args.players, args.table)  # every spec checked before a frame is played
    try:
        for pl in loaded:
            pl.plays(args.game)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    kw = dict(frames_per_pair=args.frames_per_pair, seed=args.seed, load=partial(load_player, table=args.table),
              workers=args.workers, tables=args.tables, table=args.table, max_shots=args.max_shots,
              schedule=args.schedule, game=args.game,
              progress=not (args.no_progress or args.json))
    try:
        if args.ray is not None:
            from ..experiments.ladder import schedule_pairs
            from .ray_args import ray_cluster, report

            with ray_cluster(args) as info:
                from ..experiments.executor import default_chunk
                from ..scale.executor import RayExecutor

                executor = RayExecutor(info.cpus)
                frames = args.frames_per_pair * len(schedule_pairs(len(args.players), args.schedule))
                chunk = args.ray_chunk or default_chunk(frames, info.cpus, args.tables)
                ladder = run_ladder(args.players, args.out, executor=executor, chunk=chunk, **kw)
                report("ladder", info, dict(executor.report(), chunk=chunk))
        else:
            ladder = run_ladder(args.players, args.out, **kw)
    except (ValueError, OSError) as exc:
        raise UserError(str(exc).splitlines()[0]) from None
    if args.json:
        print(json.dumps(ladder, sort_keys=True))
        return 0
    of = "" if args.game == "paper" else f" of {args.game}"
    print(f"ladder{of} of {len(args.players)} players, {args.frames_per_pair} frames a pair (seed {args.seed}); "
          f"written to {args.out}/ladder.json and ladder.png")
    width = max(len(p["spec"]) for p in ladder["players"])
    step = {s["upper"]: s for s in ladder.get("steps", [])}
    for p in ladder["players"]:
        lo, hi = p["ci95"]
        line = f"  {p['spec']:<{width}}  Elo {p['elo']:7.1f}  [{lo:7.1f}, {hi:7.1f}]  {p['frames']} frames"
        if p["spec"] in step:
            s = step[p["spec"]]
            line += f"  step over the next: {s['gap']:+6.1f} [{s['ci95'][0]:+.1f}, {s['ci95'][1]:+.1f}]"
        print(line)
    return 0
