"""The one executor seam: where evaluate, match, ladder and training run their parallel work.

An executor runs picklable task descriptions somewhere else than the
driver's loop and hands the results back; the driver merges them (in game,
frame or table order), so the result is the same wherever the work ran.
Two implementations:

* ``ProcessExecutor(workers)``: processes of this machine (``spawn`` start,
  one numba thread each), the ladder's ``--workers``;
* ``cuelearn.scale.executor.RayExecutor``: Ray tasks and actors on a cluster
  (``--ray``). ``experiments`` never imports Ray: the CLI plugs it in from
  above (tests/test_layers.py).

The interface (``Executor``):

* ``map(fn, tasks)``: ``fn(task)`` for every task, in workers; yields
  ``(index, result)`` as tasks finish (any order). ``fn`` is a module-level
  function, each task a picklable description (specs, seeds, indices: never
  a live object a worker cannot rebuild).
* ``start(cls, *args)``: an actor, ``cls(*args)`` living in a worker;
  ``actor.call(method, *args)`` (a pending answer), ``actor.tell(method,
  *args)`` (no answer wanted, run in order with the calls), ``actor.stop()``;
  ``executor.gather(pending)`` the answers in the order asked; a lost worker
  is ``WorkerLost``.
* ``share(obj)``: what to pass to many calls at once (Ray: put in the object
  store once); ``ships_files``: whether a worker may lack the driver's files
  (then a player's weights travel with its spec, ``wire_player``).

Every result is stamped in the process that computed it (``Stamped``: its
pid, and under Ray the Ray worker's id); the executor keeps them
(``worker_pids``, ``worker_ids``, ``report()``), so a test can tell that the work ran in the
workers and not in the driver (issue 19).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

__all__ = ["Executor", "ProcessExecutor", "Stamped", "WorkerLost", "WirePlayer", "wire_player", "default_chunk",
           "run_stamped", "worker_setup", "ActorHost"]


class WorkerLost(RuntimeError):
    """A worker (its process or node) went away while it held an actor."""


@dataclass
class Stamped:
    """A result with the process it was computed in."""

    value: Any
    pid: int
    worker: str | None = None  # Ray's worker id under Ray, None in a local process
    seconds: float = 0.0


_SETUP = {"done": False}


def worker_setup() -> None:
    """Once per worker process: one numba thread (a worker is one CPU)."""
    if _SETUP["done"]:
        return
    try:
        import numba

        numba.set_num_threads(1)
    except Exception:  # pragma: no cover - numba is a dependency
        pass
    _SETUP["done"] = True


def run_stamped(fn: Callable, task, worker: str | None = None) -> Stamped:
    """``fn(task)`` here, stamped with this process (called in the worker)."""
    worker_setup()
    t0 = time.perf_counter()
    value = fn(task)
    return Stamped(value, os.getpid(), worker, time.perf_counter() - t0)


class ActorHost:
    """An actor's object in its worker; every answer stamped with the worker's process."""

    def __init__(self, cls, *args):
        worker_setup()
        self.obj = cls(*args)

    def call(self, method: str, *args) -> Stamped:
        return run_stamped(lambda a: getattr(self.obj, method)(*a), args, self.worker_id())

    def worker_id(self) -> str | None:
        return None


def default_chunk(items: int, cpus: int, tables: int) -> int:
    """Items (games, frames) per task: two batches of tables, fewer when that
    leaves under two tasks per CPU of the executor."""
    return max(1, min(2 * int(tables), math.ceil(int(items) / (2 * max(1, int(cpus))))))


class Executor:
    """The seam (module docstring). Subclasses implement ``_map``, ``start``, ``gather``."""

    where = "?"          # "processes", "ray": in words, for reports
    ships_files = False  # True: workers may not see this machine's files

    def __init__(self, cpus: int = 1):
        self.cpus = max(1, int(cpus))
        self.worker_pids: set[int] = set()
        self.worker_ids: set[str] = set()
        self.stats: dict = {"chunks": 0, "task_s": 0.0}
        self._t0: float | None = None

    # ------------------------------------------------------------ bookkeeping
    def _record(self, s: Stamped) -> Any:
        self.worker_pids.add(int(s.pid))
        if s.worker:
            self.worker_ids.add(str(s.worker))
        self.stats["task_s"] = round(self.stats["task_s"] + float(s.seconds), 3)
        return s.value

    def report(self) -> dict:
        """What the work cost and where it ran (the CLI's ``ray:`` line)."""
        out = dict(self.stats)
        if self._t0 is not None:
            out["wall_s"] = round(time.perf_counter() - self._t0, 3)
        out["worker_pids"] = sorted(self.worker_pids)
        out["worker_ids"] = len(self.worker_ids)  # distinct Ray workers (0 outside Ray)
        return out

    # ------------------------------------------------------------ the interface
    def map(self, fn: Callable, tasks: Iterable) -> Iterator[tuple[int, Any]]:
        tasks = list(tasks)
        if self._t0 is None:
            self._t0 = time.perf_counter()
        self.stats["chunks"] += len(tasks)
        for k, s in self._map(fn, tasks):
            yield k, self._record(s)

    def _map(self, fn: Callable, tasks: list) -> Iterator[tuple[int, Stamped]]:  # pragma: no cover - abstract
        raise NotImplementedError

    def start(self, cls, *args):  # pragma: no cover - abstract
        raise NotImplementedError

    def gather(self, pending: list) -> list:  # pragma: no cover - abstract
        raise NotImplementedError

    def share(self, obj):
        return obj

    def close(self) -> None:
        pass


# ---------------------------------------------------------------- local processes


def _indexed(item):
    k, fn, task = item
    return k, run_stamped(fn, task)


def _actor_loop(conn, cls, args) -> None:
    host = ActorHost(cls, *args)
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        seq, method, margs, reply = msg
        try:
            out = ("ok", host.call(method, *margs))
        except BaseException as exc:  # sent back, raised in the driver
            out = ("error", exc)
        if reply:
            conn.send((seq, out))


class _ProcessActor:
    def __init__(self, ctx, cls, args):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_actor_loop, args=(child, cls, args), daemon=True)
        self.proc.start()
        child.close()
        self.seq = 0
        self.answers: dict[int, tuple] = {}

    def _send(self, method: str, args, reply: bool) -> int:
        self.seq += 1
        try:
            self.conn.send((self.seq, method, args, reply))
        except (OSError, EOFError):
            raise WorkerLost("an actor's process went away") from None
        return self.seq

    def call(self, method: str, *args):
        return (self, self._send(method, args, True))

    def tell(self, method: str, *args) -> None:
        self._send(method, args, False)

    def answer(self, seq: int):
        while seq not in self.answers:
            try:
                got, out = self.conn.recv()
            except (OSError, EOFError):
                raise WorkerLost("an actor's process went away") from None
            self.answers[got] = out
        kind, value = self.answers.pop(seq)
        if kind == "error":
            raise value
        return value

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (OSError, EOFError):
            pass
        self.proc.join(5)
        if self.proc.is_alive():  # pragma: no cover - a stuck actor
            self.proc.kill()
            self.proc.join()
        self.conn.close()


class ProcessExecutor(Executor):
    """Processes of this machine (``spawn``: nothing of the driver's state is
    inherited); a pool per ``map`` call, a process per actor."""

    where = "processes"

    def __init__(self, workers: int):
        if int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        super().__init__(int(workers))
        import multiprocessing as mp

        self.ctx = mp.get_context("spawn")

    def _map(self, fn, tasks):
        if not tasks:
            return
        with self.ctx.Pool(min(self.cpus, len(tasks)), initializer=worker_setup) as pool:
            yield from pool.imap_unordered(_indexed, [(k, fn, t) for k, t in enumerate(tasks)])

    def start(self, cls, *args):
        return _ProcessActor(self.ctx, cls, args)

    def gather(self, pending):
        return [self._record(actor.answer(seq)) for actor, seq in pending]


# ---------------------------------------------------------------- players on the wire


@dataclass(frozen=True)
class WirePlayer:
    """A player as a task carries it: its spec, and the weights file's bytes
    when the workers may not see this machine's files (``ships_files``).
    ``load(spec) -> Player`` builds it (default ``agents.load_player`` with
    ``defaults`` and ``table``); its name is ``spec``."""

    spec: str
    blob: bytes | None = None
    defaults: tuple = ()
    table: str | None = None
    load: Callable | None = field(default=None, compare=False)

    def build(self):
        """The player, in the worker; kept per process (a player is reset before every chunk)."""
        key = self._key()
        player = _CACHE.get(key) if key is not None else None
        if player is None:
            local = self.spec
            if self.blob is not None:
                from ..agents.loader import parse_spec

                name, _ = parse_spec(self.spec)
                local = _local_copy(self.blob) + self.spec[len(name):]  # the same :key=value tail
            if self.load is not None:
                player = self.load(local)
            else:
                from ..agents import load_player

                player = load_player(local, defaults=dict(self.defaults), table=self.table)
            player.name = self.spec
            if key is not None:
                if len(_CACHE) >= _CACHE_MAX:
                    _CACHE.pop(next(iter(_CACHE)))
                _CACHE[key] = player
        return player

    def _key(self):
        import pickle

        try:
            load = None if self.load is None else pickle.dumps(self.load)
        except Exception:
            return None
        return (self.spec, None if self.blob is None else hashlib.sha256(self.blob).hexdigest(), self.defaults,
                self.table, load)


_CACHE: dict = {}
_CACHE_MAX = 16


def wire_player(spec: str, *, ship: bool, defaults: dict | None = None, table: str | None = None,
                load: Callable | None = None) -> WirePlayer:
    """The ``WirePlayer`` of ``spec`` (in the driver); with ``ship``, a run
    folder's or weights file's bytes travel with it (a paper network: ~120 KB)."""
    from ..agents.loader import PLAYERS, parse_spec

    blob = None
    if ship:
        name, _ = parse_spec(spec)
        if name not in PLAYERS:
            from ..runs.checkpoint import weights_path

            blob = weights_path(name).read_bytes()
    return WirePlayer(spec, blob, tuple(sorted((defaults or {}).items())), table, load)


def _local_copy(blob: bytes) -> str:
    """The weights written once per machine into its temporary folder, under their SHA-256."""
    digest = hashlib.sha256(blob).hexdigest()
    path = Path(tempfile.gettempdir()) / f"cuelearn-ray-{digest[:32]}.safetensors"
    if not path.exists() or path.stat().st_size != len(blob):
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_bytes(blob)
        os.replace(tmp, path)
    return str(path)
