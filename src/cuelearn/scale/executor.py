"""The Ray implementation of the one executor seam (``experiments.executor``).

``RayExecutor(cpus)``: ``map`` runs every task as a Ray task (one CPU each,
all submitted at once, yielded as they finish; a task whose worker dies is
run again, ``MAX_RETRIES``), ``start`` makes a Ray actor (no restarts: a lost
actor is ``WorkerLost``), ``share`` puts an object into the object store once.
Every result is stamped in the worker (``run_stamped``) with its pid and Ray's
worker id, so the driver can tell that the work ran on the cluster.

The task's Ray name is its function's (``ray::eval_chunk``, ``ray::match_chunk``
in ``ps``), its description is pickled as it is: specs, seeds, indices and, as
workers may not see the driver's files (``ships_files``), a network's
weights (``experiments.executor.wire_player``).
"""

from __future__ import annotations

import ray

from ..experiments.executor import ActorHost, Executor, WorkerLost, run_stamped

__all__ = ["RayExecutor", "MAX_RETRIES"]

MAX_RETRIES = 3


def _worker_id() -> str | None:
    try:
        return ray.get_runtime_context().get_worker_id()
    except Exception:  # pragma: no cover - outside a worker
        return None


@ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)
def _run(fn, task):
    return run_stamped(fn, task, _worker_id())


class _RayHost(ActorHost):
    def worker_id(self) -> str | None:
        return _worker_id()


_RemoteHost = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_RayHost)


class _RayActor:
    def __init__(self, cls, args):
        self.handle = _RemoteHost.remote(cls, *args)

    def call(self, method: str, *args):
        return self.handle.call.remote(method, *args)  # (ObjectRefs among args: resolved in the worker)

    def tell(self, method: str, *args) -> None:
        self.handle.call.remote(method, *args)  # (an actor runs its calls in order)

    def stop(self) -> None:
        ray.kill(self.handle)


class RayExecutor(Executor):
    """Ray tasks and actors on the cluster ``ray.init`` joined (module docstring)."""

    where = "ray"
    ships_files = True

    def _map(self, fn, tasks):
        pending = {_run.options(name=fn.__name__).remote(fn, t): k for k, t in enumerate(tasks)}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    k = pending.pop(ref)
                    yield k, ray.get(ref)
        finally:
            for ref in pending:  # an error above (or the caller stopped): cancel the rest
                ray.cancel(ref)

    def start(self, cls, *args):
        return _RayActor(cls, args)

    def gather(self, pending):
        try:
            got = ray.get(list(pending))
        except (ray.exceptions.RayActorError, ray.exceptions.ActorUnavailableError):
            raise WorkerLost("a Ray actor was lost (its worker or node went away)") from None
        return [self._record(s) for s in got]

    def share(self, obj):
        return ray.put(obj)
