"""``cuelearn reproduce``: the paper's experiments, written to ``report/REPORT.md``.

    cuelearn reproduce [--shots N] [--seeds K] [--only table1,fig4,inputs,outputs]

Table 1 (white potted by training method), Fig. 4 (games played vs time to
finish a game), the input encodings study (bgr, gray, positions, tuples)
and the output encodings study (angle vs vector), our numbers beside the
paper's, with plots and the command for each.
"""

from __future__ import annotations

import argparse

STUDIES = ("table1", "fig4", "inputs", "outputs")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--shots", type=int, default=5000, help="shots per training run (default 5000)")
    p.add_argument("--seeds", type=int, default=2, help="training seeds per configuration (default 2)")
    p.add_argument("--only", default=",".join(STUDIES), help=f"studies to run (default {','.join(STUDIES)})")
    p.add_argument("--out", default="report", help="report folder (default report)")
    p.add_argument("--runs", default="runs/reproduce", help="training runs folder (default runs/reproduce)")
    p.add_argument("--eval-games", type=int, default=32, help="held-out games per evaluation (default 32)")
    p.add_argument("--method", choices=("positive", "negative", "negative-neutral"), default="negative",
                   help="method of the encoding studies (default negative)")
    p.add_argument("--no-progress", action="store_true")


def run(args) -> int:
    from cuelearn.cli.main import UserError

    from ..experiments.reproduce import ReproduceConfig, reproduce

    only = tuple(s.strip() for s in args.only.split(",") if s.strip())
    bad = [s for s in only if s not in STUDIES]
    if bad or not only:
        raise UserError(f"--only takes studies from {', '.join(STUDIES)}, got {args.only!r}")
    if args.shots < 1 or args.seeds < 1 or args.eval_games < 1:
        raise UserError("--shots, --seeds and --eval-games must be at least 1")
    path = reproduce(ReproduceConfig(shots=args.shots, seeds=args.seeds, out=args.out, runs=args.runs,
                                     eval_games=args.eval_games, only=only, study_method=args.method,
                                     progress=not args.no_progress))
    print(f"report written: {path}")
    return 0
