"""The ``--ray`` options of ``evaluate``, ``match``, ``ladder`` and ``train``.

Nothing here imports Ray: ``cuelearn.scale`` (and Ray with it) is imported
only when ``--ray`` is given.
"""

from __future__ import annotations

import argparse
from contextlib import ExitStack, contextmanager

from .arguments import bounded_int


def add_ray_arguments(p: argparse.ArgumentParser, *, chunk: str | None = None, train: bool = False) -> None:
    g = p.add_argument_group("Ray cluster (docs/scale.md; needs the ray extra)")
    g.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run on a Ray cluster: the head's HOST:PORT, auto (the cluster `ray start` left here) or "
                        "local (a private cluster of --ray-workers processes on 127.0.0.1); "
                        + ("Ray actors play the tables, this process learns" if train else
                           "the same results as without it"))
    g.add_argument("--ray-workers", type=bounded_int(1, 1024, "--ray-workers"), default=None, metavar="N",
                   help="with --ray local: worker processes (default: this machine's cores)")
    if chunk:
        g.add_argument("--ray-chunk", type=bounded_int(1, 10 ** 6, "--ray-chunk"), default=None, metavar="N",
                       help=f"{chunk} per Ray task (default: two batches of tables, fewer when that leaves under "
                            "two tasks per CPU of the cluster)")
    if train:
        g.add_argument("--ray-actors", type=bounded_int(1, 1024, "--ray-actors"), default=None, metavar="N",
                       help="actors playing the tables (default: one per CPU of the cluster, at most --num-envs; "
                            "a resumed run keeps its own)")
        g.add_argument("--ray-sync", type=bounded_int(1, 10 ** 6, "--ray-sync"), default=None, metavar="K",
                       help="the learner sends its weights to the actors every K steps (default 1: the local "
                            "rule; with one actor the local run, bit for bit); recorded in metadata.json")


def check_ray_arguments(args) -> None:
    from cuelearn.cli.main import UserError

    if args.ray is None:
        extra = [f for f in ("ray_workers", "ray_chunk", "ray_actors", "ray_sync") if getattr(args, f, None) is not None]
        if extra:
            raise UserError(f"--{extra[0].replace('_', '-')} needs --ray")
    elif args.ray_workers is not None and args.ray != "local":
        raise UserError("--ray-workers is for --ray local (a cluster's size is its own)")


@contextmanager
def ray_cluster(args):
    """The cluster of ``--ray`` for the block (``scale.cluster.ClusterInfo``); a UserError when there is none.
    Inside the block ``sys.stdout`` is stderr (see below): print the command's output after it."""
    from cuelearn.cli.main import UserError

    from ..scale.cluster import ClusterError, cluster

    import sys

    stack = ExitStack()
    try:
        info = stack.enter_context(cluster(args.ray, workers=args.ray_workers))
    except ClusterError as exc:
        raise UserError(str(exc)) from None
    # Ray's driver prints the cluster's error messages (a worker lost, a task retried) to sys.stdout from a
    # thread of its own: they go to stderr while connected, and the command prints its output after the block.
    real, sys.stdout = sys.stdout, sys.stderr
    try:
        with stack:
            yield info
    finally:
        sys.stdout = real


def report(what: str, info, stats: dict) -> None:
    """One line on stderr: where the work ran and what it cost."""
    import sys

    parts = [f"{k} {v}" for k, v in stats.items()]
    print(f"ray: {what} on {info.cpus} CPUs ({info.nodes} node(s)) at {info.address}: " + ", ".join(parts),
          file=sys.stderr)
