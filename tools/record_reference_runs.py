"""Record (or check) the reference runs that pin the project's numbers.

    python tools/record_reference_runs.py            # rewrite tests/data/reference_runs.json
    python tools/record_reference_runs.py --check    # compare with it, exit 1 on a difference

Each case trains a short run through the command line (``cuelearn train``,
3,000 shots, seed 0) and evaluates it (``cuelearn evaluate``, 8 games, seed
0). What is recorded: a digest of the trained weights (every tensor's name,
dtype, shape and bytes), digests of ``shots.csv`` and ``games.csv``, and the
evaluation's JSON less its timings. ``tests/test_reference_runs.py`` runs the
same cases and asserts equality, so a refactor that changes any number shows.
Re-record only in a commit whose purpose is to change the numbers.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "data" / "reference_runs.json"
SHOTS = 3000
EVAL_GAMES = 8
# (name, train arguments)
CASES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("paper-positive", ("--preset", "paper", "--method", "positive")),
    ("paper-negative", ("--preset", "paper", "--method", "negative")),
    ("paper-negative-neutral", ("--preset", "paper", "--method", "negative-neutral")),
    ("cuelearn", ("--preset", "cuelearn")),
)
# what of the evaluation JSON is compared (not its timings, paths or settings)
EVAL_KEYS = ("pot_rate", "white_potted_rate", "no_hit_rate", "mean_reward", "shots_to_clear", "cleared_rate",
             "shots", "games")


def _cli() -> list[str]:
    return [sys.executable, "-m", "cuelearn.cli.main"]


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def weights_digest(path: Path) -> str:
    """Digest of a safetensors file's tensors (not its JSON metadata)."""
    from safetensors.numpy import load_file

    h = hashlib.sha256()
    for name, arr in sorted(load_file(str(path)).items()):
        h.update(f"{name}:{arr.dtype}:{arr.shape}".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def run_case(name: str, train_args: tuple[str, ...], work: Path) -> dict:
    out = work / name
    env = dict(os.environ, PYTHONHASHSEED="0")
    subprocess.run(_cli() + ["train", *train_args, "--shots", str(SHOTS), "--seed", "0", "--out", str(out),
                             "--no-progress"], check=True, env=env, stdout=subprocess.DEVNULL)
    ev = subprocess.run(_cli() + ["evaluate", str(out), "--games", str(EVAL_GAMES), "--seed", "0", "--json"],
                        check=True, env=env, capture_output=True, text=True)
    evaluation = json.loads(ev.stdout)
    row = evaluation.get("players", [evaluation])[0]  # one object per player
    return {"weights": weights_digest(out / "model.safetensors"), "shots_csv": _sha(out / "shots.csv"),
            "games_csv": _sha(out / "games.csv"), "evaluation": {k: row[k] for k in EVAL_KEYS}}


def run_all() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        return {name: run_case(name, args, Path(tmp)) for name, args in CASES}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the recorded reference instead of writing it")
    args = ap.parse_args()
    got = run_all()
    if args.check:
        want = json.loads(REFERENCE.read_text())
        bad = [k for k in want if want[k] != got.get(k)]
        for k in bad:
            print(f"{k}: differs", file=sys.stderr)
        return 1 if bad else 0
    REFERENCE.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
    print(f"wrote {REFERENCE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
