"""Evaluation: a player plays whole games on held-out layouts; per-shot rates
and shots to clear, each with a 95% confidence interval.

Players (``make_player``): ``random``, ``expert``, or a run folder / weights
file of a trained network. A network plays as the paper's player does
(section 2.1.4): the shot is drawn from the Gaussian about its output with
the spread of its rank and its confidence, and the confidence follows the
player's rule shot by shot (``Exploration``); its weights are frozen. Each
game starts at the confidence the training reached and keeps its own
confidence (one player per table). This is what lets a player out of the
paper's oscillation (section 3): played with a fixed spread, a player whose
shot pots the white from its spot gets the same table back and repeats the
shot for the rest of the game. ``greedy``: the network's output plus the
rank's spread only, no confidence (deterministic at rank 0, so such loops
stay). ``rank`` overrides the player's rank.

Layouts: ``random`` -- game g of evaluation seed S starts from the random
layout seeded with ``eval_seed(S, g)`` (>= 10^9, never a training seed);
``rack`` -- every game starts from the rack (the seed then only drives the
player's noise).

Metrics, per shot over all shots of all games: ``pot_rate`` (shots that
pot at least one red), ``white_potted_rate``, ``no_hit_rate`` (shots whose
first contact is not a red: in this game every object ball is red, so the
white touched nothing), ``mean_reward``; per game: ``shots_to_clear`` (shots
the game took; a game not cleared within ``max_shots`` counts as
``max_shots``, so with uncleared games it is a lower bound) and
``cleared_rate``. Shots of one game are not independent, so the intervals
come from a cluster (game-level) percentile bootstrap: games are resampled
with replacement (2,000 resamples, seeded) and each rate recomputed as total
events / total shots of the resample.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..agents.exploration import Exploration
from ..agents.expert import Expert
from ..agents.players import ExpertPlayer, NetworkPlayer, Player, RandomPlayer
from .common import balls_of_tables, eval_seed, make_vector_env

__all__ = ["make_player", "evaluate_player", "bootstrap_ci", "METRICS", "EvalResult", "format_table"]

METRICS = ("pot_rate", "white_potted_rate", "no_hit_rate", "mean_reward", "shots_to_clear", "cleared_rate")
N_BOOT = 2000


@dataclass
class EvalResult:
    """Per-game counts and the metrics (``{"mean": .., "ci95": [lo, hi]}``)."""

    player: str
    games: dict[str, np.ndarray]
    metrics: dict[str, dict]
    shots: int
    seconds: float
    settings: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        out = {k: self.metrics[k] for k in METRICS}
        out.update(shots=self.shots, games=int(len(self.games["shots"])), player=self.player,
                   seconds=round(self.seconds, 3), shots_per_s=round(self.shots / max(self.seconds, 1e-9), 1),
                   ci_method=f"cluster bootstrap over games, {N_BOOT} percentile resamples",
                   settings=self.settings)
        return out


def make_player(spec: str, *, rank: float | None = None, greedy: bool = False, max_speed: float = 6.0
                ) -> tuple[Player, dict]:
    """The player named by ``spec`` and the settings it needs (observation,
    action, table, max_speed). ValueError for a file that is not cuelearn weights."""
    if spec == "random":
        return RandomPlayer("vector"), {"observation": "tuples", "action": "vector", "max_speed": max_speed}
    if spec == "expert":
        p = ExpertPlayer(Expert(max_speed=max_speed), rank=float(rank or 0.0), action_encoding="vector")
        return p, {"observation": "tuples", "action": "vector", "max_speed": max_speed}
    from ..agents.checkpoint import load_weights

    learner, info = load_weights(spec)
    speed = float(info.get("max_speed", max_speed))
    r = float(info.get("rank", 0.0) if rank is None else rank)
    conf = float(info.get("confidence", 1.0))
    # the run's own confidence rule (older weights carry none: the defaults)
    expl = Exploration(rank=r, explore=0.0 if greedy else 1.0, confidence=min(1.0, max(0.0, conf)),
                       step=float(info.get("confidence_step", Exploration.step)),
                       target_success=float(info.get("target_success", Exploration.target_success)),
                       max_speed=speed)
    player = NetworkPlayer(learner, expl, action_encoding=info.get("action", "vector"), name=str(spec))
    settings = {"observation": info.get("observation", "tuples"), "action": info.get("action", "vector"),
                "table": info.get("table", "pool-7ft"), "max_speed": speed, "rank": r, "confidence": conf,
                "greedy": bool(greedy)}
    return player, settings


def bootstrap_ci(num: np.ndarray, den: np.ndarray | None, rng: np.random.Generator, n_boot: int = N_BOOT
                 ) -> dict:
    """Mean (sum num / sum den, or mean num) and the 95% percentile interval
    from resampling the rows (games)."""
    num = np.asarray(num, dtype=np.float64)
    n = num.shape[0]
    if n == 0:
        return {"mean": float("nan"), "ci95": [float("nan"), float("nan")]}
    idx = rng.integers(0, n, (n_boot, n))
    if den is None:
        mean = float(num.mean())
        boots = num[idx].mean(axis=1)
    else:
        den = np.asarray(den, dtype=np.float64)
        mean = float(num.sum() / max(den.sum(), 1e-12))
        boots = num[idx].sum(axis=1) / np.maximum(den[idx].sum(axis=1), 1e-12)
    lo, hi = np.percentile(boots, [2.5, 97.5])
    return {"mean": mean, "ci95": [float(lo), float(hi)]}


def evaluate_player(player: Player, *, games: int = 32, seed: int = 0, layouts: str = "random",
                    observation: str = "tuples", action: str = "vector", table: str = "pool-7ft",
                    max_shots: int = 300, max_speed: float = 6.0, num_envs: int = 16,
                    progress: bool = False, settings: dict | None = None) -> EvalResult:
    """Play ``games`` games with ``player`` and measure it (module docstring)."""
    if layouts not in ("random", "rack"):
        raise ValueError(f"layouts must be 'random' or 'rack', got {layouts!r}")
    if int(games) < 1:
        raise ValueError(f"games must be >= 1, got {games}")
    n_tab = max(1, min(int(num_envs), int(games)))
    env = make_vector_env(n_tab, observation, action, table, max_shots, layouts, max_speed)
    rng = np.random.default_rng([int(seed), 0xE7A1])
    g_shots = np.zeros(games, dtype=np.int64)
    g_pots = np.zeros(games, dtype=np.int64)  # shots that potted >= 1 red
    g_white = np.zeros(games, dtype=np.int64)
    g_nohit = np.zeros(games, dtype=np.int64)
    g_reward = np.zeros(games, dtype=np.float64)
    g_cleared = np.zeros(games, dtype=bool)
    seeds = [eval_seed(seed, g) for g in range(n_tab)]
    obs, _ = env.reset(seed=seeds)
    game_of = np.arange(n_tab)  # game played on each table; -1: idle
    next_game = n_tab
    t0 = time.perf_counter()
    total = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=games, unit="game", desc=f"evaluate {player.name}", dynamic_ncols=True)
    live = isinstance(player, NetworkPlayer) and player.exploration.explore > 0
    conf0 = player.exploration.confidence if live else 0.0
    conf = np.full(n_tab, conf0)
    try:
        while np.any(game_of >= 0):
            balls = balls_of_tables(env) if player.needs_balls else None
            if live:
                actions = player.act(obs, balls, rng, conf)
            else:
                actions = player.act(obs, balls, rng)
            obs, rewards, terms, truncs, info = env.step(np.asarray(actions, dtype=np.float32))
            if live:
                conf = player.exploration.next_confidence(conf, np.asarray(rewards) > 0)
            potted, white, hit = info["potted"], info["white_potted"], info["hit_red"]
            done = np.asarray(terms) | np.asarray(truncs)
            reset_mask = np.zeros(n_tab, dtype=bool)
            new_seeds = [None] * n_tab
            for i in range(n_tab):
                g = game_of[i]
                if g < 0:
                    continue
                total += 1
                g_shots[g] += 1
                g_pots[g] += int(len(potted[i]) > 0)
                g_white[g] += int(bool(white[i]))
                g_nohit[g] += int(not bool(hit[i]))
                g_reward[g] += float(rewards[i])
                if done[i]:
                    g_cleared[g] = bool(terms[i])
                    if bar is not None:
                        bar.update(1)
                    conf[i] = conf0
                    if next_game < games:
                        game_of[i] = next_game
                        new_seeds[i] = eval_seed(seed, next_game)
                        reset_mask[i] = True
                        next_game += 1
                    else:
                        game_of[i] = -1
            if reset_mask.any():
                obs, _ = env.reset(seed=new_seeds, options={"reset_mask": reset_mask})
    finally:
        if bar is not None:
            bar.close()
        env.close()
    seconds = time.perf_counter() - t0
    brng = np.random.default_rng([int(seed), 0xB007])
    metrics = {
        "pot_rate": bootstrap_ci(g_pots, g_shots, brng),
        "white_potted_rate": bootstrap_ci(g_white, g_shots, brng),
        "no_hit_rate": bootstrap_ci(g_nohit, g_shots, brng),
        "mean_reward": bootstrap_ci(g_reward, g_shots, brng),
        "shots_to_clear": bootstrap_ci(g_shots, None, brng),
        "cleared_rate": bootstrap_ci(g_cleared.astype(float), None, brng),
    }
    per_game = {"shots": g_shots, "pots": g_pots, "white": g_white, "no_hit": g_nohit, "reward": g_reward,
                "cleared": g_cleared}
    st = dict(settings or {})
    st.update(games=int(games), seed=int(seed), layouts=layouts, max_shots=int(max_shots), tables=n_tab,
              observation=observation, action=action)
    return EvalResult(player.name, per_game, metrics, int(total), seconds, st)


def format_table(results: list[EvalResult]) -> str:
    """A plain-text table: one row per metric, one column per player."""
    names = [r.player if len(r.player) <= 24 else "..." + r.player[-21:] for r in results]
    rows = [("metric",) + tuple(names)]
    fmt = {"pot_rate": "pct", "white_potted_rate": "pct", "no_hit_rate": "pct", "cleared_rate": "pct",
           "mean_reward": "num", "shots_to_clear": "num"}
    for m in METRICS:
        cells = []
        for r in results:
            v = r.metrics[m]
            if fmt[m] == "pct":
                cells.append(f"{100 * v['mean']:.1f}% [{100 * v['ci95'][0]:.1f}, {100 * v['ci95'][1]:.1f}]")
            else:
                cells.append(f"{v['mean']:.2f} [{v['ci95'][0]:.2f}, {v['ci95'][1]:.2f}]")
        rows.append((m,) + tuple(cells))
    rows.append(("shots",) + tuple(str(r.shots) for r in results))
    widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + "\n95% CI: cluster (per-game) percentile bootstrap, 2,000 resamples.\n"
