"""``simulate_batch`` throughput by numba threading layer and OpenMP wait policy,
on an idle machine and beside a busy process.

    .venv/bin/python bench/bench_threading.py [--rounds 3] [--seconds 4]

Each configuration runs in its own process (the layer and the wait policy are
fixed when numba's threads start) with 2 threads, on two workloads from the
racked table of ``bench/data/racked_200.jsonl``:

* env-like calls: 32 tables per ``simulate_batch`` call, each followed by
  0.5 ms of Python work on the calling thread (what the vector env does every
  step: decode, score, encode; numba's threads wait in between);
* one big call: 2,000 tables at once.

"contended" runs one CPU-bound process (a Python busy loop) beside it. Each
figure is the best of ``--rounds`` interleaved rounds, in shots per second:
on a machine other people also use, the best round is the one least
disturbed by them (the median is printed too). Configurations: numba's default (``NUMBA_THREADING_LAYER=default``
and no ``OMP_WAIT_POLICY``, what a user got before cuelearn chose a default),
``omp`` with ``OMP_WAIT_POLICY`` active / passive, ``workqueue``, ``tbb``
when it is installed, and cuelearn's default (no variable set). Prints a
Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RACK = ROOT / "bench/data/racked_200.jsonl"

_WORKER = r"""
import json, sys, time
import numpy as np
import numba
from cuelearn.physics import BallState, simulate_batch
from cuelearn.physics.io import parse_request
seconds = float(sys.argv[2])
reqs = [parse_request(json.loads(l)) for l in open(sys.argv[1]) if l.strip()]
ids = reqs[0].state.ids
def stack(rs):
    return (BallState(ids, np.stack([r.state.pos for r in rs]), np.stack([r.state.vel for r in rs]),
                      np.stack([r.state.spin for r in rs]), np.stack([r.state.motion for r in rs])),
            np.stack([r.strike.as_array() for r in rs]))
small = [stack(reqs[k:k + 32]) for k in range(0, 192, 32)]
big = stack((reqs * 10)[:2000])
simulate_batch("pool-7ft", *small[0], 0, validate=False)  # load the kernels, start the threads
out = {"layer": numba.threading_layer(), "threads": numba.get_num_threads()}
def python_work(seconds=0.0005):
    t = time.perf_counter() + seconds
    x = 0
    while time.perf_counter() < t:
        x += 1
    return x
shots, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    for st, sk in small:
        simulate_batch("pool-7ft", st, sk, 0, validate=False)
        python_work()
        shots += len(sk)
out["small"] = shots / (time.perf_counter() - t0)
shots, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    simulate_batch("pool-7ft", *big, 0, validate=False)
    shots += len(big[1])
out["big"] = shots / (time.perf_counter() - t0)
print(json.dumps(out))
"""

_BUSY = "while True:\n    pass\n"

CONFIGS = {
    "numba default": {"NUMBA_THREADING_LAYER": "default"},
    "omp, OMP_WAIT_POLICY=active": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": "active"},
    "omp, OMP_WAIT_POLICY=passive": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": "passive"},
    "workqueue": {"NUMBA_THREADING_LAYER": "workqueue"},
    "tbb": {"NUMBA_THREADING_LAYER": "tbb"},
    "cuelearn default (no variable set)": {},
}
_CLEAR = ("NUMBA_THREADING_LAYER", "OMP_WAIT_POLICY")


def _tbb_available() -> bool:
    try:
        import tbb  # noqa: F401
        return True
    except ImportError:
        return False


def measure(extra: dict, seconds: float) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in _CLEAR}
    env.update(extra, NUMBA_NUM_THREADS="2")
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", _WORKER, str(RACK), str(seconds)], env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=4.0, help="seconds per workload per measurement")
    args = ap.parse_args()
    configs = {k: v for k, v in CONFIGS.items() if k != "tbb" or _tbb_available()}
    results: dict = {(c, load): [] for c in configs for load in ("idle", "contended")}
    layers = {}
    for _ in range(args.rounds):
        for load in ("idle", "contended"):
            busy = subprocess.Popen([sys.executable, "-c", _BUSY]) if load == "contended" else None
            try:
                time.sleep(0.5 if busy else 0.0)
                for c, extra in configs.items():
                    r = measure(extra, args.seconds)
                    layers[c] = r["layer"]
                    results[(c, load)].append(r)
            finally:
                if busy is not None:
                    busy.kill()
                    busy.wait()
    print(f"{os.cpu_count()} cores, 2 threads, best (median) of {args.rounds} rounds; load average at the end "
          f"{os.getloadavg()[0]:.1f}. Shots per second:\n")
    print("| configuration (layer in use) | env-like calls, idle | env-like calls, contended | one big call, idle | "
          "one big call, contended | worst case / best idle |")
    print("|---|---|---|---|---|---|")
    stat = {(c, w, load): (max(r[w] for r in results[(c, load)]), float(np.median([r[w] for r in results[(c, load)]])))
            for c in configs for w in ("small", "big") for load in ("idle", "contended")}
    top = {w: max(stat[(c, w, "idle")][0] for c in configs) for w in ("small", "big")}
    for c in configs:
        worst = min(stat[(c, w, load)][0] / top[w] for w in ("small", "big") for load in ("idle", "contended"))
        cells = " | ".join(f"{stat[(c, w, load)][0]:,.0f} ({stat[(c, w, load)][1]:,.0f})"
                           for w in ("small", "big") for load in ("idle", "contended"))
        print(f"| {c} ({layers[c]}) | {cells} | {worst:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
