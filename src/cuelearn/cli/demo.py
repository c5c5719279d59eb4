"""``cuelearn demo`` (``make demo``): train the paper's best configuration,
cuelearn's preset and the taught player, evaluate them beside the planner
and the random and expert players, write the report.

    cuelearn demo [--shots 5000] [--strong-shots 60000] [--taught-shots 20000] [--planner-games 16]
                  [--games 64] [--out report] [--runs runs/demo]

Trains tuples-in / vector-out, 75-150-100-20-3, negative reinforcement for
5,000 shots on 16 tables, the ``cuelearn`` preset (``runs/demo-cuelearn``)
for 60,000 and the ``taught`` preset (``runs/demo-taught``) for 20,000 with
its learning curve; evaluates them, the planner and both baselines on
held-out random layouts; draws the planner's rank curve; and writes
``report/REPORT.md`` (demo section) with plots and GIFs of the taught player
and the planner. A few minutes on 2 cores.
"""

from __future__ import annotations

import argparse

from .arguments import SEED_MAX, seed


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--shots", type=int, default=5000, help="training shots (default 5000)")
    p.add_argument("--strong-shots", type=int, default=60000,
                   help="training shots of the cuelearn preset trained beside it (default 60000; 0: skip)")
    p.add_argument("--taught-shots", type=int, default=20000,
                   help="training shots of the taught preset, evaluated at a quarter, a half and the end "
                        "(default 20000; 0: skip)")
    p.add_argument("--planner-games", type=int, default=16,
                   help="held-out games per rank of the planner's rank curve (default 16; 0: skip)")
    p.add_argument("--games", type=int, default=64, help="held-out evaluation games per player (default 64)")
    p.add_argument("--out", default="report", help="report folder (default report)")
    p.add_argument("--runs", default="runs/demo", help="training run folder (default runs/demo; replaced)")
    p.add_argument("--seed", type=seed, default=0, help=f"training and evaluation seed, 0 to {SEED_MAX:,} (default 0)")
    p.add_argument("--no-gif", action="store_true", help="skip the GIF")
    p.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    import time

    from cuelearn.cli.main import UserError

    from ..experiments.reproduce import run_demo

    if args.shots < 1 or args.games < 1:
        raise UserError("--shots and --games must be at least 1")
    if min(args.strong_shots, args.taught_shots, args.planner_games) < 0:
        raise UserError("--strong-shots, --taught-shots and --planner-games must be 0 (skip) or more")
    t0 = time.perf_counter()
    path = run_demo(shots=args.shots, out=args.out, runs=args.runs, games=args.games, seed=args.seed,
                    progress=not args.no_progress, gif=not args.no_gif, strong_shots=args.strong_shots,
                    taught_shots=args.taught_shots, planner_games=args.planner_games)
    print(f"report written: {path} ({time.perf_counter() - t0:.0f} s)")
    return 0
