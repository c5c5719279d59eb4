"""Plots of training runs (matplotlib, Agg backend, PNG).

* ``learning_curve``: moving averages over shots of the reward, the
  white-potted rate and the no-hit rate, with the confidence on a second axis.
* ``fig4``: the paper's Fig. 4 -- games played against the shots each took
  to finish (with several tables, the k-th game of each table at k, and
  their mean); games stopped at the shot limit are drawn hollow.
* ``compare_curves``: several runs' moving-average curves on one axis.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_run", "learning_curve", "fig4", "compare_curves", "moving_average", "games_by_table"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, title: str = "") -> Path:
    """Title (above every panel), lay out, write ``path`` as PNG and free the figure."""
    import matplotlib.pyplot as plt

    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def moving_average(x, window: int) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return x
    w = max(1, min(int(window), x.size))
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.empty_like(x)
    # trailing window, shorter at the start
    for_idx = np.arange(1, x.size + 1)
    lo = np.maximum(0, for_idx - w)
    out[:] = (c[for_idx] - c[lo]) / (for_idx - lo)
    return out


def _columns(rows, *names, kind=float):
    return [np.array([kind(r[n]) if r[n] != "" else np.nan for r in rows]) for n in names]


def learning_curve(shots: list[dict], path, title: str = "", window: int = 500) -> Path:
    plt = _plt()
    reward, white, hit, conf = _columns(shots, "reward", "white_potted", "hit_red", "confidence")
    x = np.arange(1, len(reward) + 1)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(x, moving_average(reward, window), color="tab:green", label="reward per shot")
    ax[0].axhline(0, color="0.7", lw=0.8)
    ax[0].set_xlabel("shots played")
    ax[0].set_ylabel(f"reward (moving mean, {window} shots)")
    ax2 = ax[0].twinx()
    ax2.plot(x, conf, color="tab:purple", lw=0.8, alpha=0.7, label="confidence")
    ax2.set_ylim(-0.02, 1.02)
    ax2.set_ylabel("confidence")
    # one legend for both axes, under the panel, so no curve covers it
    h0, l0 = ax[0].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax[0].legend(h0 + h2, l0 + l2, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8,
                 frameon=False)
    ax[1].plot(x, 100 * moving_average(white, window), color="tab:red", label="white potted")
    ax[1].plot(x, 100 * moving_average(1 - hit, window), color="tab:blue", label="no red hit")
    ax[1].set_xlabel("shots played")
    ax[1].set_ylabel(f"% of shots (moving mean, {window} shots)")
    ax[1].set_ylim(0, 100)
    ax[1].legend(fontsize=8)
    return _save(fig, path, title)


def games_by_table(games: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every finished game: its number among the games of its table
    (1, 2, ...), the shots it took, and whether it cleared the table. With one
    table this is the paper's games-played axis; with N tables played side by
    side, game k of every table is a k-th game (ordering all games by when
    they finished would put the short first games of the N tables first)."""
    by_table: dict[str, list[dict]] = {}
    for g in games:
        by_table.setdefault(str(g["table"]), []).append(g)
    k, n, c = [], [], []
    for rows in by_table.values():
        for j, g in enumerate(sorted(rows, key=lambda g: int(g["end_shot"])), start=1):
            k.append(j)
            n.append(int(g["shots"]))
            c.append(bool(int(g["cleared"])))
    return np.array(k, dtype=int), np.array(n, dtype=int), np.array(c, dtype=bool)


def fig4(games: list[dict], path, title: str = "", max_shots: int | None = None) -> Path:
    plt = _plt()
    k, length, cleared = games_by_table(games)
    fig, ax = plt.subplots(figsize=(6, 4))
    if k.size:
        jitter = (np.random.default_rng(0).random(k.size) - 0.5) * 0.25 if k.max() < k.size else 0.0
        ax.scatter(k[cleared] + (jitter[cleared] if np.ndim(jitter) else 0), length[cleared], color="tab:blue",
                   s=14, alpha=0.6, label="cleared the table", zorder=3)
        ax.scatter(k[~cleared] + (jitter[~cleared] if np.ndim(jitter) else 0), length[~cleared], facecolors="none",
                   edgecolors="tab:red", s=14, label="stopped at the shot limit", zorder=3)
        ks = np.unique(k)
        ax.plot(ks, [length[k == j].mean() for j in ks], color="0.3", lw=1.2, label="mean over tables")
        ax.legend(fontsize=8)
    if max_shots:
        ax.axhline(max_shots, color="0.8", lw=0.8, ls="--")
    ax.set_xlabel("games played (per table)")
    ax.set_ylabel("shots to finish the game")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "Games played vs time to finish a game (cf. the paper's Fig. 4)", fontsize=9)
    return _save(fig, path)


def compare_curves(series: dict[str, list[dict]], path, column: str = "reward", window: int = 500,
                   ylabel: str | None = None, title: str = "", scale: float = 1.0) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for label, rows in series.items():
        (v,) = _columns(rows, column)
        ax.plot(np.arange(1, len(v) + 1), scale * moving_average(v, window), label=label)
    ax.set_xlabel("shots played")
    ax.set_ylabel(ylabel or f"{column} (moving mean, {window} shots)")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    return _save(fig, path)


def plot_run(run_dir, window: int | None = None) -> list[Path]:
    """The run folder's learning curve and Fig. 4 (``learning_curve.png``, ``fig4_games.png``)."""
    import json

    from .report import read_csv

    run = Path(run_dir)
    shots = read_csv(run / "shots.csv")
    games = read_csv(run / "games.csv")
    try:
        cfg = json.loads((run / "config.json").read_text())
    except (OSError, ValueError):
        cfg = {}
    w = window or max(50, min(500, len(shots) // 10))
    player = cfg.get("player", {}) if isinstance(cfg, dict) else {}
    method = player.get("reinforcement", {}).get("method", "")
    net = player.get("network", {}).get("kind", "mlp")
    inputs = "candidate pots" if net == "candidates" else player.get("observation", "")
    title = f"{method} reinforcement, {inputs} in, {player.get('action', '')} out"
    return [learning_curve(shots, run / "learning_curve.png", title, w),
            fig4(games, run / "fig4_games.png", max_shots=cfg.get("max_shots"))]


def plot_curves(series: dict[str, list[dict]], path, title: str = "") -> Path:
    """Learning curves (``bench/bench_curves.py`` rows): pot rate and shots to
    clear a table against shots trained, one line per series, 95% intervals as bars."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for label, rows in series.items():
        x = np.array([r["shots"] for r in rows], dtype=float)
        for a, key, scale in ((ax[0], "pot_rate", 100.0), (ax[1], "shots_to_clear", 1.0)):
            m = np.array([r[key]["mean"] for r in rows]) * scale
            lo = np.array([r[key]["ci95"][0] for r in rows]) * scale
            hi = np.array([r[key]["ci95"][1] for r in rows]) * scale
            a.errorbar(x, m, yerr=[m - lo, hi - m], marker="o", ms=4, capsize=3, label=label)
    ax[0].set_ylabel("a red potted, % of shots (held-out layouts)")
    ax[1].set_ylabel("shots to clear a table (300: not cleared)")
    for a in ax:
        a.set_xscale("log")
        a.set_xlabel("shots trained")
        a.legend(fontsize=8)
    ax[0].set_ylim(0, 100)
    ax[1].set_ylim(bottom=0)
    return _save(fig, path, title)


def plot_rank_curve(rows: list[dict], path, title: str = "") -> Path:
    """Pot rate and shots to clear against the execution-noise rank (rows with
    ``rank``, ``pot_rate``, ``shots_to_clear``: ``{"mean", "ci95"}``)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    r = np.array([row["rank"] for row in rows], dtype=float)
    x = np.where(r > 0, r, 0.5)  # rank 0 drawn at 0.5 on the log axis
    for a, key, scale, label in ((ax[0], "pot_rate", 100.0, "a red potted, % of shots"),
                                 (ax[1], "shots_to_clear", 1.0, "shots to clear a table")):
        m = np.array([row[key]["mean"] for row in rows]) * scale
        lo = np.array([row[key]["ci95"][0] for row in rows]) * scale
        hi = np.array([row[key]["ci95"][1] for row in rows]) * scale
        a.errorbar(x, m, yerr=[m - lo, hi - m], marker="o", ms=4, capsize=3)
        a.set_xscale("log")
        a.set_xticks(x)
        a.set_xticklabels([f"{v:g}" for v in r])
        a.set_xlabel("rank (execution noise, tournament units)")
        a.set_ylabel(label)
        a.set_ylim(bottom=0)
    return _save(fig, path, title)

