"""Connecting to a Ray cluster: ``cluster(address)``, one sentence when it fails.

``address``:

* ``host:port`` -- the head's GCS address (``ray start --head --port PORT``;
  ``ray://host:port`` for Ray Client also passes through to ``ray.init``);
* ``auto`` -- the cluster ``ray start`` left on this machine (or ``RAY_ADDRESS``);
* ``local`` -- a private cluster of ``workers`` processes on this machine,
  started here on 127.0.0.1 and stopped when the block ends.

Before ``ray.init`` the address is tried with a plain TCP connection (5 s),
and ``ray.init`` itself runs under a deadline (``timeout``): Ray retries an
unreachable head for minutes, a command should say in seconds that nothing
answers there (``ClusterError``, one sentence).

Authentication: when this machine has a Ray token (``~/.ray/auth_token``,
``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH``) and ``RAY_AUTH_MODE`` is unset,
the token is presented (``RAY_AUTH_MODE=token``), as Ray itself does for
``auto``; a head started without authentication accepts it as well.

Loopback: a head on 127.0.0.1 and its clients listen on loopback only when
``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` is set for both (docs/scale.md); it is
set here (unless the environment sets it) for ``local`` and for an address on
127.0.0.1 / localhost. A multi-machine cluster must not set it (Ray then
refuses worker nodes).
"""

from __future__ import annotations

import ipaddress
import os
import socket
import threading
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["ClusterError", "ClusterInfo", "cluster", "parse_address", "LoopbackHead", "free_port", "cluster_pids",
           "LOOPBACK_ENV"]

LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
CONNECT_TIMEOUT_S = 20.0
PROBE_TIMEOUT_S = 5.0


class ClusterError(RuntimeError):
    """No Ray cluster to work on (one sentence)."""


@dataclass
class ClusterInfo:
    address: str      # what was asked for
    cpus: int         # CPUs of the whole cluster (what tasks and actors are spread over)
    nodes: int


def parse_address(address: str) -> tuple[str, int] | None:
    """(host, port) of ``host:port`` or ``ray://host:port``; None for ``auto`` and ``local``.

    Raises:
        ClusterError: anything else.
    """
    a = str(address).strip()
    if a in ("auto", "local"):
        return None
    rest = a[len("ray://"):] if a.startswith("ray://") else a
    host, sep, port = rest.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ClusterError(f"--ray takes HOST:PORT (the head's address), auto or local, got {address!r}")
    return host, int(port)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _probe(address: str, host: str, port: int) -> None:
    try:
        with socket.create_connection((host, port), timeout=PROBE_TIMEOUT_S):
            pass
    except socket.gaierror:
        raise ClusterError(f"no Ray cluster at {address}: the host name {host!r} does not resolve") from None
    except socket.timeout:
        raise ClusterError(f"no Ray cluster at {address}: nothing answered within {PROBE_TIMEOUT_S:.0f} s") from None
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise ClusterError(f"no Ray cluster at {address}: {why.lower()} (is `ray start --head` running there?)") \
            from None


def _init_quietly(**kwargs) -> None:
    import logging

    import ray

    ray.init(logging_level=logging.ERROR, log_to_driver=False, **kwargs)


def _token_available() -> bool:
    return bool(os.environ.get("RAY_AUTH_TOKEN") or os.environ.get("RAY_AUTH_TOKEN_PATH")
                or os.path.isfile(os.path.expanduser("~/.ray/auth_token")))


def _connect(address: str, timeout: float) -> None:
    """``ray.init(address)`` under a deadline (it retries an unreachable head for minutes).

    While it tries, file descriptor 2 goes to /dev/null: Ray's core logs each
    failed try there, once a second, from a thread Python cannot stop. If no
    head answers, that thread goes on trying until the process ends, so fd 2
    stays muted and ``sys.stderr`` moves to the real stderr for what the
    command still has to say.
    """
    import sys

    box: dict = {}

    def go() -> None:
        try:
            _init_quietly(address=address)
            box["ok"] = True
        except BaseException as exc:  # reported below, in the caller's thread
            box["error"] = exc

    sys.stderr.flush()
    saved = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    os.close(null)
    t = threading.Thread(target=go, name="ray-connect", daemon=True)
    t.start()
    t.join(timeout)
    if not t.is_alive():  # done, either way: the real stderr back
        os.dup2(saved, 2)
        os.close(saved)
    else:
        sys.stderr = os.fdopen(saved, "w", buffering=1)
    if "ok" in box:
        return
    if "error" in box:
        first = str(box["error"]).strip().splitlines()
        raise ClusterError(f"could not join the Ray cluster at {address}: "
                           f"{first[0] if first else type(box['error']).__name__}") from None
    raise ClusterError(f"could not join the Ray cluster at {address}: something listens there but no Ray head "
                       f"answered within {timeout:.0f} s (a head with token authentication needs its token here: "
                       "~/.ray/auth_token, RAY_AUTH_TOKEN or RAY_AUTH_TOKEN_PATH)")


@contextmanager
def cluster(address: str, *, workers: int | None = None, timeout: float = CONNECT_TIMEOUT_S):
    """Join (or, for ``local``, start) a Ray cluster for the block; yields :class:`ClusterInfo`."""
    target = parse_address(address)
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address != "local" and "RAY_AUTH_MODE" not in os.environ and _token_available():
        # as ray.init does for "auto": present the token (a head without authentication accepts it too)
        os.environ["RAY_AUTH_MODE"] = "token"
    if address == "local" or (target is not None and _is_loopback(target[0])):
        os.environ.setdefault(LOOPBACK_ENV, "0")
    try:
        import ray
    except ImportError:
        raise ClusterError("--ray needs Ray: pip install 'cuelearn[ray]'") from None
    if os.environ.get(LOOPBACK_ENV) == "0":
        # Ray reads the switch when it is imported: a caller that imported it before would get a head
        # (local) listening on every interface; the constant is what the switch sets (ray 2.60).
        try:
            import ray._private.ray_constants as constants

            constants.ENABLE_RAY_CLUSTER = False
        except (ImportError, AttributeError):  # pragma: no cover - another Ray than the pinned one
            pass
    if ray.is_initialized():  # (a library caller that connected already)
        yield _info(address)
        return
    if address == "local":
        n = int(workers) if workers else (os.cpu_count() or 1)
        if n < 1:
            raise ClusterError(f"--ray-workers must be at least 1, got {workers}")
        _init_quietly(address="local", num_cpus=n, include_dashboard=False, _node_ip_address="127.0.0.1",
                      object_store_memory=512 * 1024 ** 2)
    else:
        if target is not None:
            _probe(address, *target)
        _connect(address, timeout)
    try:
        info = _info(address)
        if info.cpus < 1:
            raise ClusterError(f"the Ray cluster at {address} has no CPUs to run on")
        yield info
    finally:
        ray.shutdown()


def _info(address: str) -> ClusterInfo:
    import ray

    res = ray.cluster_resources()
    nodes = sum(1 for n in ray.nodes() if n.get("Alive"))
    return ClusterInfo(address=str(address), cpus=int(res.get("CPU", 0)), nodes=nodes)


class LoopbackHead:
    """A one-machine Ray cluster on 127.0.0.1 (tests, benchmarks): ``ray start
    --head --block`` in its own process group, ended by its id (``stop``).

    ``env`` is added to the head's environment (and so its workers'); the
    loopback switch is always set. ``temp_dir`` keeps its sessions out of
    /tmp/ray (where ``--ray auto`` of other users looks).
    """

    def __init__(self, *, port: int | None = None, cpus: int = 2, temp_dir: str | None = None,
                 env: dict | None = None, ray_exe: str | None = None):
        import shutil
        import sys
        import tempfile

        self.port = int(port) if port else free_port()
        self.cpus = int(cpus)
        self.address = f"127.0.0.1:{self.port}"
        self.temp_dir = temp_dir or tempfile.mkdtemp(prefix="cuelearn-ray-")
        self.env = dict(os.environ, **(env or {}))
        self.env[LOOPBACK_ENV] = "0"
        self.env.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        exe = ray_exe or os.path.join(os.path.dirname(sys.executable), "ray")
        self.ray_exe = exe if os.path.exists(exe) else (shutil.which("ray") or "ray")
        self.proc = None
        self.log_path = os.path.join(self.temp_dir, "head.log")

    def start(self, timeout: float = 90.0) -> "LoopbackHead":
        import subprocess
        import time

        cmd = [self.ray_exe, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(self.port),
               "--num-cpus", str(self.cpus), "--include-dashboard=false", "--disable-usage-stats",
               "--temp-dir", self.temp_dir, "--block"]
        log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        log.close()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise ClusterError(f"ray start exited with status {self.proc.returncode} (see {self.log_path})")
            with open(self.log_path, "rb") as fh:
                if b"Ray runtime started" in fh.read():
                    return self
            time.sleep(0.25)
        self.stop()
        raise ClusterError(f"ray start did not come up within {timeout:.0f} s (see {self.log_path})")

    def pids(self) -> list[int]:
        """The cluster's processes: the head's process group and every descendant."""
        return cluster_pids(self.proc.pid) if self.proc is not None else []

    def stop(self, grace: float = 5.0) -> None:
        import signal
        import time

        if self.proc is None:
            return
        pgid = self.proc.pid  # (start_new_session: the group's id is the head's pid)
        members = self.pids()
        try:
            os.killpg(pgid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline and self.proc.poll() is None:
            time.sleep(0.1)
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        for pid in members:  # (any descendant that left the group)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.wait()
        self.proc = None

    def __enter__(self) -> "LoopbackHead":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def cluster_pids(root: int) -> list[int]:
    """``root``, the members of its process group and all their descendants (from /proc)."""
    parent: dict[int, int] = {}
    group: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                stat = fh.read()
        except OSError:
            continue
        fields = stat[stat.rfind(")") + 2:].split()
        parent[int(d)], group[int(d)] = int(fields[1]), int(fields[2])
    out = {root} | {p for p, g in group.items() if g == root}
    grew = True
    while grew:
        grew = False
        for p, pp in parent.items():
            if pp in out and p not in out:
                out.add(p)
                grew = True
    return sorted(out)
