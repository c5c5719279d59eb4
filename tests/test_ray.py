"""Ray (issue 15): evaluate, match, ladder and train on a cluster give the local results.

A loopback cluster is started for the module (``scale.cluster.LoopbackHead``:
``ray start --head --node-ip-address 127.0.0.1 --port <free> --num-cpus 2
--include-dashboard=false --disable-usage-stats --block`` in its own process
group, ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` for it and for the commands,
a random token for authentication) and ended by its group id at the end. The
commands run as subprocesses, as a user runs them; their JSON is compared
with the same command's without ``--ray``, timings left out.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import importlib.util

HAVE_RAY = importlib.util.find_spec("ray") is not None  # (not imported here: the commands under test import it)

needs_ray = pytest.mark.skipif(not HAVE_RAY, reason="ray is not installed (pip install 'cuelearn[ray]')")

SRC = Path(__file__).resolve().parents[1] / "src"
TIMINGS = {"seconds", "shots_per_s", "frames_per_s"}
TOKEN = secrets.token_hex(32)


def _env(**extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.update({"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": TOKEN,
                "RAY_USAGE_STATS_ENABLED": "0", "OMP_WAIT_POLICY": "passive"})
    env.update(extra)
    return env


def cuelearn(*args, timeout: float = 300, check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run([sys.executable, "-m", "cuelearn", *map(str, args)], env=_env(), capture_output=True,
                       text=True, timeout=timeout)
    if check:
        assert r.returncode == 0, (args, r.returncode, r.stderr[-3000:])
    return r


def _less_timings(x):
    if isinstance(x, dict):
        return {k: _less_timings(v) for k, v in x.items() if k not in TIMINGS}
    if isinstance(x, list):
        return [_less_timings(v) for v in x]
    return x


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    if not HAVE_RAY:
        pytest.skip("ray is not installed (pip install 'cuelearn[ray]')")
    from cuelearn.scale.cluster import LoopbackHead

    h = LoopbackHead(cpus=2, env=_env())
    h.start()
    try:
        yield h
    finally:
        h.stop()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A small trained network (local), for the network rows of evaluate and ladder."""
    out = tmp_path_factory.mktemp("ray-run") / "net"
    cuelearn("train", "--shots", 64, "--num-envs", 4, "--seed", 2, "--out", out, "--no-progress")
    return out


# ---------------------------------------------------------------- without a cluster


def test_without_ray_flag_nothing_of_ray_is_imported():
    code = ("import sys\nfrom cuelearn.cli.main import main\n"
            "rc = main(['evaluate', 'random', '--games', '2', '--max-shots', '5', '--no-progress'])\n"
            "assert rc == 0, rc\nprint('RAY' if any(m == 'ray' or m.startswith('ray.') for m in sys.modules) else 'NO-RAY')\n")
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "NO-RAY"


def test_ray_flags_need_ray():
    r = cuelearn("evaluate", "random", "--games", 2, "--ray-chunk", 2, check=False)
    assert r.returncode == 2 and "--ray-chunk needs --ray" in r.stderr


@needs_ray
def test_table_slices_and_env_states_round_trip():
    from cuelearn.scale.train import merge_env_states, split_env_state, table_slices

    assert table_slices(5, 2) == [[0, 1], [2, 3, 4]]
    assert table_slices(4, 1) == [[0, 1, 2, 3]]
    assert sum(table_slices(17, 4), []) == list(range(17))
    arrays = {"pos": np.arange(5 * 3).reshape(5, 3), "over": np.array([1, 0, 1, 0, 0], dtype=bool)}
    info = {"layouts": list("abcde"), "rngs": [{"s": i} for i in range(5)]}
    parts = split_env_state(arrays, info, table_slices(5, 2))
    back_a, back_i = merge_env_states(parts)
    assert all(np.array_equal(back_a[k], arrays[k]) for k in arrays) and back_i == info


# ---------------------------------------------------------------- bad addresses


@needs_ray
def test_bad_address_is_one_sentence_within_30_s():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    r = cuelearn("evaluate", "random", "--games", 2, "--ray", f"127.0.0.1:{port}", check=False, timeout=60)
    assert time.monotonic() - t0 < 30
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cuelearn evaluate: error: no Ray cluster at 127.0.0.1:"), r.stderr
    r = cuelearn("evaluate", "random", "--ray", "nowhere", check=False)
    assert r.returncode == 2 and "--ray takes HOST:PORT" in r.stderr


@needs_ray
@pytest.mark.slow
def test_something_else_listening_is_one_sentence_within_30_s():
    """A port that accepts connections but is no Ray head: Ray would retry for minutes."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(16)
    try:
        t0 = time.monotonic()
        r = cuelearn("match", "random", "random", "--frames", 2, "--ray", f"127.0.0.1:{srv.getsockname()[1]}",
                     check=False, timeout=60)
        assert time.monotonic() - t0 < 30
    finally:
        srv.close()
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "no Ray head answered" in lines[0], r.stderr


# ---------------------------------------------------------------- the same results


@needs_ray
def test_evaluate_on_the_cluster_equals_local(head, run_dir):
    specs = ["random", "expert:rank=1", str(run_dir)]  # the network's weights travel to the workers
    args = ["evaluate", *specs, "--games", 10, "--seed", 7, "--max-shots", 40, "--num-envs", 4, "--json"]
    local = json.loads(cuelearn(*args).stdout)
    r = cuelearn(*args, "--ray", head.address, "--ray-chunk", 3)  # 4 chunks a player, 4/4/2 tables each
    assert "ray: evaluate on 2 CPUs" in r.stderr and "chunks 12" in r.stderr
    assert _less_timings(json.loads(r.stdout)) == _less_timings(local)
    assert local["players"][2]["shots"] > 0


@needs_ray
def test_match_on_the_cluster_equals_local(head):
    args = ["match", "expert:rank=1", "random", "--frames", 6, "--seed", 3, "--max-shots", 30, "--tables", 4,
            "--json", "--records"]
    local = json.loads(cuelearn(*args).stdout)
    ray_ = json.loads(cuelearn(*args, "--ray", head.address, "--ray-chunk", 2).stdout)
    assert _less_timings(ray_) == _less_timings(local)
    assert len(local["records"]) == 6


def _ladder_args(out, specs):
    return ["ladder", *specs, "--frames-per-pair", 4, "--seed", 5, "--max-shots", 30, "--tables", 4, "--out", out,
            "--json", "--no-progress"]


def _lines(path: Path) -> list[dict]:
    return sorted((json.loads(x) for x in path.read_text().splitlines()), key=lambda r: (r["pair"], r["frame"]))


@needs_ray
def test_ladder_on_the_cluster_equals_local(head, run_dir, tmp_path):
    specs = ["random", "expert:rank=1", str(run_dir)]
    local = json.loads(cuelearn(*_ladder_args(tmp_path / "local", specs)).stdout)
    ray_ = json.loads(cuelearn(*_ladder_args(tmp_path / "ray", specs), "--ray", head.address, "--ray-chunk", 3).stdout)
    assert ray_ == local
    for name in ("ladder.json", "ladder-args.json"):
        assert json.loads((tmp_path / "ray" / name).read_text()) == json.loads((tmp_path / "local" / name).read_text())
    assert _lines(tmp_path / "ray" / "results.jsonl") == _lines(tmp_path / "local" / "results.jsonl")


@needs_ray
def test_a_killed_ladder_driver_continues_from_its_saved_frames(head, tmp_path):
    """The driver writes each chunk's frames as it comes back: killed, the rerun plays only the rest."""
    specs = ["random", "expert:rank=1", "expert:rank=4"]
    args = ["ladder", *specs, "--frames-per-pair", 16, "--seed", 9, "--max-shots", 60, "--tables", 2, "--json",
            "--no-progress"]
    local = json.loads(cuelearn(*args, "--out", tmp_path / "local").stdout)
    out = tmp_path / "ray"
    cmd = [sys.executable, "-m", "cuelearn", *map(str, args), "--out", str(out), "--ray", head.address,
           "--ray-chunk", "2"]
    p = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    results = out / "results.jsonl"
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and p.poll() is None:
        if results.exists() and results.read_bytes().count(b"\n") >= 4:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    before = results.read_bytes().count(b"\n")
    assert 4 <= before < 48, before  # killed mid-way, with frames saved
    again = json.loads(cuelearn(*args, "--out", out, "--ray", head.address, "--ray-chunk", 2).stdout)
    assert again == local
    assert len(results.read_text().splitlines()) == 48  # each frame once: the rerun played only the missing ones


def _worker_running(head, name: str) -> int | None:
    for pid in head.pids():
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if cmdline.startswith(f"ray::{name}".encode()):
            return pid
    return None


@needs_ray
def test_a_killed_worker_gives_the_same_result(head):
    """SIGKILL a worker while it plays a chunk: Ray runs the chunk again, the output is unchanged."""
    args = ["evaluate", "expert", "--games", 96, "--seed", 11, "--max-shots", 300, "--num-envs", 8, "--json"]
    local = json.loads(cuelearn(*args).stdout)
    cmd = [sys.executable, "-m", "cuelearn", *map(str, args), "--ray", head.address, "--ray-chunk", "48"]
    p = subprocess.Popen(cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and time.monotonic() < deadline and p.poll() is None:
        pid = _worker_running(head, "eval_chunk")
        if pid is not None:
            time.sleep(0.1)  # mid-way through its chunk
            try:
                os.kill(pid, signal.SIGKILL)
                killed = pid
            except ProcessLookupError:
                pass
        time.sleep(0.02)
    out, err = p.communicate(timeout=300)
    assert killed is not None, "no worker was seen playing a chunk"
    assert p.returncode == 0, err[-3000:]
    assert "will be retried" in err, err[-3000:]  # (Ray's word, on stderr: the kill hit a running chunk)
    assert _less_timings(json.loads(out)) == _less_timings(local)


# ---------------------------------------------------------------- training


def _tensors_and_meta(path: Path):
    from cuelearn.runs.checkpoint import read_safetensors

    return read_safetensors(path)


def _assert_same_run(a: Path, b: Path, ignore=("elapsed", "resumed")) -> None:
    for name in ("shots.csv", "games.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    ca, cb = (json.loads((x / "config.json").read_text()) for x in (a, b))
    ca.pop("shots"), cb.pop("shots")  # (the target a run was created with; --resume --shots sets a new one)
    assert ca == cb
    for name in ("model.safetensors", "checkpoint.safetensors"):
        ta, ma = _tensors_and_meta(a / name)
        tb, mb = _tensors_and_meta(b / name)
        assert set(ta) == set(tb), name
        for k in ta:
            assert np.array_equal(ta[k], tb[k]), (name, k)
        if name == "model.safetensors":
            assert ma == mb
    sa = json.loads(_tensors_and_meta(a / "checkpoint.safetensors")[1]["state"])
    sb = json.loads(_tensors_and_meta(b / "checkpoint.safetensors")[1]["state"])
    for s in (sa, sb):
        for k in ignore:
            s.pop(k, None)
    assert sa == sb


@needs_ray
def test_train_with_one_actor_and_sync_1_equals_the_local_run(head, tmp_path):
    args = ["train", "--shots", 96, "--num-envs", 4, "--seed", 4, "--method", "negative", "--checkpoint-every", 40,
            "--no-progress"]
    cuelearn(*args, "--out", tmp_path / "local")
    cuelearn(*args, "--out", tmp_path / "ray", "--ray", head.address, "--ray-actors", 1, "--ray-sync", 1)
    _assert_same_run(tmp_path / "local", tmp_path / "ray", ignore=("elapsed", "ray"))
    meta = json.loads((tmp_path / "ray" / "metadata.json").read_text())
    assert meta["ray"]["actors"] == 1 and meta["ray"]["sync"] == 1


@needs_ray
def test_train_on_the_cluster_writes_a_run_that_resumes_exactly_and_evaluates(head, tmp_path):
    """Two actors, weights every 2 steps: stopped at 64 shots and resumed to 128, the run is the run
    that went to 128 at once; evaluate (local and on the cluster) loads it."""
    args = ["train", "--num-envs", 4, "--seed", 6, "--method", "negative", "--checkpoint-every", 16,
            "--no-progress", "--ray", head.address]
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    cuelearn(*args, "--shots", 128, "--ray-sync", 2, "--out", whole)
    cuelearn(*args, "--shots", 64, "--ray-sync", 2, "--out", parts)
    cuelearn("train", "--resume", "--out", parts, "--shots", 128, "--no-progress", "--ray", head.address)
    _assert_same_run(whole, parts)
    meta = json.loads((whole / "metadata.json").read_text())
    assert (meta["ray"]["actors"], meta["ray"]["sync"], meta["ray"]["tables"]) == (2, 2, [2, 2])
    assert meta["shots"] == 128 and meta["finished"]
    # a run of two actors does not continue as a local run, nor with another sync
    r = cuelearn("train", "--resume", "--out", whole, "--shots", 160, "--no-progress", check=False)
    assert r.returncode == 2 and "continue it with --ray" in r.stderr
    r = cuelearn("train", "--resume", "--out", whole, "--shots", 160, "--no-progress", "--ray", head.address,
                 "--ray-sync", 3, check=False)
    assert r.returncode == 2 and "--ray-sync 3 differs from the run's 2" in r.stderr
    ev = ["evaluate", whole, "--games", 3, "--max-shots", 20, "--json"]
    local = json.loads(cuelearn(*ev).stdout)
    assert local["players"][0]["shots"] > 0
    assert _less_timings(json.loads(cuelearn(*ev, "--ray", head.address).stdout)) == _less_timings(local)


# ---------------------------------------------------------------- loopback only


def _listeners(pids: list[int]) -> list[tuple[str, int, int]]:
    """(address, port, pid) of every listening TCP socket the processes hold (/proc/net/tcp, tcp6)."""
    import ipaddress

    inode_pid: dict[int, int] = {}
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith("socket:["):
                inode_pid[int(target[8:-1])] = pid
    out = []
    for name in ("tcp", "tcp6"):
        try:
            rows = Path(f"/proc/net/{name}").read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            f = row.split()
            if f[3] != "0A":  # LISTEN
                continue
            inode = int(f[9])
            if inode not in inode_pid:
                continue
            hexaddr, hexport = f[1].split(":")
            raw = bytes.fromhex(hexaddr)
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))  # each 32-bit word is host-endian
            addr = ipaddress.ip_address(raw)
            out.append((str(addr), int(hexport, 16), inode_pid[inode]))
    return out


def _on_loopback(address: str) -> bool:
    import ipaddress

    a = ipaddress.ip_address(address)
    if isinstance(a, ipaddress.IPv6Address) and a.ipv4_mapped is not None:
        a = a.ipv4_mapped
    return a.is_loopback


DRIVER = """
import sys
from cuelearn.scale.cluster import cluster
from cuelearn.scale.executor import RayExecutor
from cuelearn.experiments.evaluate import EvalChunk, eval_chunk
from cuelearn.experiments.executor import wire_player
with cluster(sys.argv[1]) as info:
    assert info.cpus == 2, info
    # the workers up and busy, so that their listeners are there too
    list(RayExecutor(2).map(eval_chunk, [EvalChunk(wire_player("random", ship=True), (g,), 0, "random", 3, 1)
                                         for g in range(4)]))
    print("READY", flush=True)
    sys.stdin.read()
"""


@needs_ray
def test_every_listener_of_the_cluster_and_its_driver_is_on_loopback(head):
    """Read the listening sockets of the head's processes and of a connected driver: all on 127.0.0.1."""
    p = subprocess.Popen([sys.executable, "-c", DRIVER, head.address], env=_env(), stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.strip() == "READY", (line, p.stderr.read() if p.poll() is not None else "")
        found = _listeners(head.pids() + cluster_pids_of(p.pid))
    finally:
        p.stdin.close()
        p.wait(timeout=60)
    ports = {port for _, port, _ in found}
    assert head.port in ports, found  # the GCS: the check reads real sockets
    assert p.pid in {pid for _, _, pid in found}, found  # and the driver's own
    bad = [x for x in found if not _on_loopback(x[0])]
    assert not bad, bad


def cluster_pids_of(pid: int) -> list[int]:
    from cuelearn.scale.cluster import cluster_pids

    return cluster_pids(pid)


LOCAL_DRIVER = """
import sys
from cuelearn.scale.cluster import cluster
from cuelearn.scale.executor import RayExecutor
from cuelearn.experiments.evaluate import EvalChunk, eval_chunk
from cuelearn.experiments.executor import wire_player
with cluster("local", workers=2) as info:
    assert info.cpus == 2, info
    list(RayExecutor(2).map(eval_chunk, [EvalChunk(wire_player("random", ship=True), (g,), 0, "random", 3, 1)
                                         for g in range(4)]))
    print("READY", flush=True)
    sys.stdin.read()
"""


@needs_ray
def test_ray_local_starts_a_private_cluster_on_loopback_that_plays_the_same():
    """``--ray local``: the cluster the command starts itself listens on 127.0.0.1 only (the command sets
    the loopback switch: it is not in this environment) and gives the local output."""
    env = _env()
    env.pop("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER")
    p = subprocess.Popen([sys.executable, "-c", LOCAL_DRIVER], env=env, stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.strip() == "READY", (line, p.stderr.read() if p.poll() is not None else "")
        pids = cluster_pids_of(p.pid)
        found = _listeners(pids)
        names = {Path(f"/proc/{pid}/comm").read_text().strip() for _, _, pid in found}
    finally:
        p.stdin.close()
        p.wait(timeout=60)
    assert {"gcs_server", "raylet"} <= names, names  # the check reads the private cluster's sockets
    bad = [x for x in found if not _on_loopback(x[0])]
    assert not bad, bad
    args = ["evaluate", "random", "expert", "--games", 6, "--seed", 2, "--max-shots", 25, "--json"]
    local = json.loads(cuelearn(*args).stdout)
    assert _less_timings(json.loads(cuelearn(*args, "--ray", "local", "--ray-workers", 2).stdout)) == \
        _less_timings(local)


# ---------------------------------------------------------------- where the work ran


def _run_pid(*args) -> tuple[int, str, str]:
    """(the command's own pid, stdout, stderr) of ``cuelearn ARGS``."""
    p = subprocess.Popen([sys.executable, "-m", "cuelearn", *map(str, args)], env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err[-3000:]
    return p.pid, out, err


def _assert_on_workers(head, driver: int, pids: list[int], ray_workers: int) -> None:
    """Every result was stamped in the process that computed it (``experiments.executor.run_stamped``):
    none is the command's own, the living ones are the cluster's, and Ray gave them worker ids."""
    assert pids, "no task reported the process it ran in"
    assert driver not in pids, f"the work ran in the command's own process {driver}"
    cluster = set(head.pids())
    alive = [p for p in pids if Path(f"/proc/{p}").exists()]
    assert all(p in cluster for p in alive), (pids, sorted(cluster))
    assert 1 <= ray_workers <= len(pids), f"{ray_workers} Ray worker ids for processes {pids}: not run by Ray"


def _reported(stderr: str) -> tuple[list[int], int]:
    """(worker_pids, worker_ids) of the command's ``ray:`` line."""
    import re

    m = re.search(r"worker_pids \[([0-9, ]*)\], worker_ids (\d+)", stderr)
    assert m, stderr[-2000:]
    return [int(x) for x in m.group(1).split(",") if x.strip()], int(m.group(2))


@needs_ray
@pytest.mark.parametrize("what", ["evaluate", "match", "ladder"])
def test_the_work_runs_on_the_clusters_workers(head, tmp_path, what):
    """Catches --ray work computed in the driver (the results would still equal
    the local ones): every task's result is stamped with its process, which must
    be one of the cluster's workers (in the head's process group), never the
    command's own, and with a Ray worker id. Planted once each: the chunks of
    ``evaluate_on``, ``match_on`` and the ladder's ``_run_chunks`` computed (and
    stamped) in the driver; and ``--ray`` evaluate handed to local processes
    (``ProcessExecutor``): each failed here."""
    args = {"evaluate": ["evaluate", "random", "--games", 4, "--max-shots", 20, "--num-envs", 2],
            "match": ["match", "random", "expert:rank=1", "--frames", 4, "--max-shots", 20, "--tables", 2],
            "ladder": ["ladder", "random", "expert:rank=1", "--frames-per-pair", 4, "--max-shots", 20, "--tables", 2,
                       "--out", tmp_path / "l"]}[what]
    driver, _, err = _run_pid(*args, "--json", "--ray", head.address, "--ray-chunk", 2)
    _assert_on_workers(head, driver, *_reported(err))


@needs_ray
def test_training_steps_run_on_the_clusters_actors(head, tmp_path):
    """The same for train --ray: the actors' steps ran in the cluster's workers (metadata.json's
    ray.worker_pids and worker_ids). Planted once each: the actors made in the driver
    (``RayExecutor.start`` hosting them here), and ``RayTrainer`` on local processes: each failed here."""
    driver, _, _ = _run_pid("train", "--shots", 16, "--num-envs", 2, "--seed", 1, "--no-progress", "--out",
                            tmp_path / "r", "--ray", head.address, "--ray-actors", 2)
    meta = json.loads((tmp_path / "r" / "metadata.json").read_text())
    _assert_on_workers(head, driver, meta["ray"]["worker_pids"], len(meta["ray"]["worker_ids"]))
    assert len(meta["ray"]["worker_pids"]) == 2  # one process per actor
