"""Physics benchmark: cuelearn side by side with pooltool 0.6.0, in one run.

    .venv/bin/python bench/bench_physics.py [--pooltool-python /work/.venv-pooltool/bin/python]

Scenarios: 200 random centre-ball shots (V0 0.5-6 m/s, phi 0-360 deg) from a
racked 15-ball table (``bench/data/racked_200.jsonl``), and the 300 2-4 ball
scenarios of the differential test. Same models on both sides
(frictional-inelastic + han-2005 on the rack; each scenario's own models on
the small ones). If the pooltool interpreter is missing, pooltool's figures
are read from the committed reference run (``bench/data/racked_200_pooltool.jsonl``)
and the table says so. Prints a Markdown report.

Before/after a change of the physics, in one run on one machine:

    .venv/bin/python bench/bench_physics.py --compare-src /path/to/old/src --rounds 5

times this tree's ``src`` and each ``--compare-src`` in turn, each in its own
process, for ``--rounds`` interleaved rounds, and prints the median of the
rounds for each (nothing else is measured then).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RACK = ROOT / "bench/data/racked_200.jsonl"
SMALL = ROOT / "tests/data/diff_scenarios.jsonl"
POOLTOOL_RUNNER = ROOT / "tools/pooltool_reference/run_pooltool.py"


def _load(path: Path) -> list[dict]:
    return [json.loads(l) for l in path.read_text().splitlines() if l.strip()]


def time_cuelearn(scenarios: list[dict]) -> dict:
    from cuelearn.physics import simulate
    from cuelearn.physics.io import parse_request

    reqs = [parse_request(s) for s in scenarios]
    simulate(reqs[0].table, reqs[0].state, reqs[0].strike, models=reqs[0].models, record=False)  # compile/load
    ms, events = [], []
    c0 = time.process_time()
    for r in reqs:
        t0 = time.perf_counter()
        res = simulate(r.table, r.state, r.strike, models=r.models, record=False, validate=False)
        ms.append((time.perf_counter() - t0) * 1e3)
        events.append(res.n_events)
    cpu = time.process_time() - c0
    return {"ms": np.array(ms), "events": np.array(events), "cpu_s": cpu}


def time_pooltool(scenarios_path: Path, python: str | None) -> tuple[dict, str]:
    if python and Path(python).exists():
        with tempfile.TemporaryDirectory() as home:
            out = Path(home) / "out.jsonl"
            subprocess.run([python, str(POOLTOOL_RUNNER), "--in", str(scenarios_path), "--out", str(out), "--time",
                            "--quiet"], check=True, env={**os.environ, "HOME": home})
            recs = _load(out)
        source = "measured in this run"
    else:
        recs = _load(ROOT / "bench/data/racked_200_pooltool.jsonl") if scenarios_path == RACK else []
        source = "committed reference run (pooltool not installed here)"
    if not recs:
        return {}, "not available"
    return {"ms": np.array([r["ms"] for r in recs]), "events": np.array([r["events"] for r in recs])}, source


def batch_throughput(scenarios: list[dict], repeat: int) -> dict:
    import numba

    from cuelearn.physics import BallState, simulate_batch
    from cuelearn.physics.io import parse_request

    reqs = [parse_request(s) for s in scenarios] * repeat
    ids = reqs[0].state.ids
    states = BallState(ids, np.stack([r.state.pos for r in reqs]), np.stack([r.state.vel for r in reqs]),
                       np.stack([r.state.spin for r in reqs]), np.stack([r.state.motion for r in reqs]))
    strikes = np.stack([r.strike.as_array() for r in reqs])
    simulate_batch(reqs[0].table, BallState(ids, states.pos[:2], states.vel[:2], states.spin[:2], states.motion[:2]),
                   strikes[:2], 0)
    t0 = time.perf_counter()
    out = simulate_batch(reqs[0].table, states, strikes, 0, validate=False)
    dt = time.perf_counter() - t0
    return {"shots": len(reqs), "seconds": dt, "shots_per_s": len(reqs) / dt,
            "events_per_s": float(out.n_events.sum()) / dt, "threads": numba.get_num_threads()}


_FIRST_SHOT = """
import time; t0 = time.perf_counter()
from cuelearn.physics import BallState, Strike, simulate
simulate("pool-7ft", BallState.at_rest(["cue", "1"], [[0.5, 0.5], [0.5, 1.5]]), Strike("cue", 2.0, 90.0))
print(time.perf_counter() - t0)
"""

_BATCH_MEMORY = """
import json, resource, sys, numpy as np
from cuelearn.physics import BallState, simulate_batch
from cuelearn.physics.io import parse_request
reqs = [parse_request(json.loads(l)) for l in open(sys.argv[1]) if l.strip()]
B = 10_000
reqs = (reqs * (B // len(reqs) + 1))[:B]
st = BallState(reqs[0].state.ids, np.stack([r.state.pos for r in reqs]), np.stack([r.state.vel for r in reqs]),
               np.stack([r.state.spin for r in reqs]), np.stack([r.state.motion for r in reqs]))
strikes = np.stack([r.strike.as_array() for r in reqs])
del reqs
out = simulate_batch("pool-7ft", st, strikes, 0)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def first_shot_seconds(empty_cache: bool) -> float:
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as cache:
        if empty_cache:
            env["NUMBA_CACHE_DIR"] = cache
        out = subprocess.run([sys.executable, "-c", _FIRST_SHOT], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def batch_peak_memory_mb() -> float:
    out = subprocess.run([sys.executable, "-c", _BATCH_MEMORY, str(RACK)], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _row(name: str, ms: np.ndarray, events: np.ndarray) -> str:
    return (f"| {name} | {ms.mean():.3f} | {np.median(ms):.3f} | {ms.max():.2f} | {events.mean():.1f} | "
            f"{events.sum() / (ms.sum() / 1e3):,.0f} |")


def _worker(batch_repeat: int) -> None:
    """One round of cuelearn timings with the cuelearn on sys.path, as JSON."""
    rack, small = _load(RACK), _load(SMALL)
    r = time_cuelearn(rack)
    cpu = r["cpu_s"]  # this process's CPU time over the shots: what other jobs on the machine disturb least
    s = time_cuelearn(small)
    b = batch_throughput(rack, batch_repeat)
    print(json.dumps({"rack_cpu_s": cpu, "rack_mean_ms": float(r["ms"].mean()), "rack_median_ms": float(np.median(r["ms"])),
                      "rack_events": int(r["events"].sum()), "small_mean_ms": float(s["ms"].mean()),
                      "small_median_ms": float(np.median(s["ms"])), "small_events": int(s["events"].sum()),
                      "batch_shots_per_s": b["shots_per_s"], "threads": b["threads"]}))


def compare(sources: list[str], rounds: int, batch_repeat: int) -> int:
    trees = [str(ROOT / "src")] + [str(Path(p).resolve()) for p in sources]
    runs: dict[str, list[dict]] = {t: [] for t in trees}
    # the same threading for every tree (cuelearn sets a default only where the user has not)
    wait = os.environ.get("OMP_WAIT_POLICY", "passive")
    base_env = {**os.environ, "OMP_WAIT_POLICY": wait}
    for t in trees:  # compile (or load the cache of) each tree first, untimed
        subprocess.run([sys.executable, __file__, "--worker", "--batch-repeat", "1"], check=True,
                       env={**base_env, "PYTHONPATH": t}, capture_output=True)
    for _ in range(rounds):
        for t in trees:
            out = subprocess.run([sys.executable, __file__, "--worker", "--batch-repeat", str(batch_repeat)],
                                 check=True, env={**base_env, "PYTHONPATH": t}, capture_output=True, text=True)
            runs[t].append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(f"Median of {rounds} interleaved rounds (each tree in its own process, OMP_WAIT_POLICY={wait}; "
          f"load average at the end {os.getloadavg()[0]:.1f}):\n")
    print("| source tree | racked mean ms | racked median ms | racked CPU ms, 200 shots | 2-4 balls mean ms | "
          "2-4 balls median ms | batch shots/s | events (racked, small) |")
    print("|---|---|---|---|---|---|---|---|")
    for t in trees:
        rs = runs[t]
        med = {k: float(np.median([r[k] for r in rs])) for k in rs[0]}
        print(f"| {t} | {med['rack_mean_ms']:.3f} | {med['rack_median_ms']:.3f} | {med['rack_cpu_s'] * 1e3:.1f} | "
              f"{med['small_mean_ms']:.3f} | "
              f"{med['small_median_ms']:.3f} | {med['batch_shots_per_s']:,.0f} | "
              f"{rs[0]['rack_events']}, {rs[0]['small_events']} |")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pooltool-python", default="/work/.venv-pooltool/bin/python")
    ap.add_argument("--batch-repeat", type=int, default=10, help="racked shots x this many tables in the batch run")
    ap.add_argument("--compare-src", action="append", default=[], metavar="SRC",
                    help="also time the cuelearn under this src folder, interleaved with this tree's (repeatable)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds with --compare-src (default 5)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        _worker(args.batch_repeat)
        return 0
    if args.compare_src:
        return compare(args.compare_src, args.rounds, args.batch_repeat)

    import numba
    import platform

    rack, small = _load(RACK), _load(SMALL)
    ours_rack = time_cuelearn(rack)
    ours_small = time_cuelearn(small)
    pt_rack, pt_rack_src = time_pooltool(RACK, args.pooltool_python)
    pt_small, pt_small_src = time_pooltool(SMALL, args.pooltool_python)
    batch = batch_throughput(rack, args.batch_repeat)
    warm = first_shot_seconds(empty_cache=False)
    cold = first_shot_seconds(empty_cache=True)
    peak = batch_peak_memory_mb()

    print(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba {numba.__version__}, {numba.get_num_threads()} threads.\n")
    print("Per shot, one core (cuelearn `simulate(..., record=False)`; pooltool `pt.simulate`):\n")
    print("| simulator / scenarios | mean ms | median ms | max ms | mean events | events/s |")
    print("|---|---|---|---|---|---|")
    print(_row("cuelearn, racked 200", ours_rack["ms"], ours_rack["events"]))
    if pt_rack:
        print(_row(f"pooltool 0.6.0, racked 200 ({pt_rack_src})", pt_rack["ms"], pt_rack["events"]))
    print(_row("cuelearn, 2-4 balls (300)", ours_small["ms"], ours_small["events"]))
    if pt_small:
        print(_row(f"pooltool 0.6.0, 2-4 balls ({pt_small_src})", pt_small["ms"], pt_small["events"]))
    print()
    if pt_rack:
        print(f"- Racked table: cuelearn is **{pt_rack['ms'].mean() / ours_rack['ms'].mean():.0f}x** faster than pooltool "
              f"in mean time per shot ({np.median(pt_rack['ms']) / np.median(ours_rack['ms']):.0f}x in median); target 30x.")
    if pt_small:
        print(f"- 2-4 balls: **{pt_small['ms'].mean() / ours_small['ms'].mean():.0f}x** in mean time per shot.")
    print(f"- `simulate_batch`, {batch['shots']:,} racked shots on {batch['threads']} threads: "
          f"**{batch['shots_per_s']:,.0f} shots/s** ({batch['events_per_s']:,.0f} events/s, {batch['seconds']:.2f} s); target 2,000 shots/s.")
    print(f"- First shot in a new process (import + simulate): **{warm:.2f} s** with a warm numba cache (target < 1 s), "
          f"{cold:.1f} s with an empty one.")
    print(f"- Peak memory (max RSS of the whole process) for a batch of 10,000 racked tables: **{peak:.0f} MB** (target < 300 MB).")
    print("- Event counts differ from pooltool's because a racked break is chaotic: micrometre differences "
          "(contact placement, tie order) grow into different ball paths; see the differential test for agreement.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
