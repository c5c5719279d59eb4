"""Elo ratings from frame results: a maximum-likelihood Bradley-Terry fit with
draws as half points (the method of Ordo and BayesElo).

The model
---------
Player i, rated r_i, is expected to score ``E(r_i - r_j) = 1 / (1 + 10^(-(r_i
- r_j) / 400))`` per frame against player j (``agents.rating.expected_score``;
a frame scores 1 for a win, 1/2 for a draw, 0 for a loss). The ratings
maximise the log-likelihood

    sum over pairs (i, j):  S_ij log E(r_i - r_j) + (N_ij - S_ij) log E(r_j - r_i)

where N_ij frames were played between i and j and S_ij is i's score in them
(wins + draws / 2): a draw counts as half a win and half a loss, as in Ordo.
Only differences are defined, so one player, the anchor, is fixed at 0:
``"random"`` when it plays, else the first player named.

A player that wins (or loses) every frame has no finite maximum (its rating
runs off to +-infinity), and the bootstrap meets such records often in small
samples. So every pair that played gets ``prior_draws`` virtual drawn frames
(default 1; BayesElo's "prior" of virtual draws): every rating stays finite,
a perfect record of n frames against one opponent reads as 400 log10(2 n /
prior_draws + 1) Elo (920 for n = 100), and an even pair is untouched. The
pull towards 0 this adds is small once pairs have played many frames (one
virtual frame in n).

The fit is Newton's method on the (strictly concave) log-likelihood over the
non-anchor ratings, with step halving; it needs the players connected by the
frames played (else the gap between groups is undefined: ValueError).

Intervals
---------
95 % percentile intervals by bootstrap over frames: each pair's frames are
resampled with replacement (as many as it played; as a frame enters only by
its result, this is a multinomial draw of the pair's wins, draws and losses),
the ratings refitted, ``n_boot`` times, with a generator seeded by ``seed``:
the same results and seed give the same intervals. The anchor's interval is
[0, 0]: the others' say how far each lies from it, so they widen along a
chain of players away from the anchor (the errors of the steps add up) and
say little about whether two neighbours differ. That is what ``steps``
says: players in Elo order, each step's gap (upper minus lower) with the
95 % interval of that difference over the same resamples. For orientation, the
standard error of a difference from N frames near an even score is about
350 / sqrt(N) Elo (200-400 frames per pair for +-20-25 Elo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from ..agents.rating import ELO_SCALE, expected_score

__all__ = ["fit_elo", "EloFit", "pair_counts", "expected_score", "DEFAULT_PRIOR_DRAWS", "N_BOOT"]

DEFAULT_PRIOR_DRAWS = 1.0
N_BOOT = 1000
_NAT = ELO_SCALE / math.log(10.0)  # Elo per natural log-odds unit
_PURPOSE = 0xE10


@dataclass
class EloFit:
    """The fitted ladder.

    players: names, in the order given. elo: (K,) Elo, anchor 0. ci95: (K, 2)
    bootstrap 95 % intervals. frames: (K,) frames each played. score: (K,)
    each player's mean score per frame over all its frames. pairs: per pair
    (i < j in ``players`` order) ``{"a", "b", "frames", "wins", "draws",
    "losses", "score"}`` from a's side, score = (wins + draws/2) / frames.
    """

    players: list[str]
    elo: np.ndarray
    ci95: np.ndarray
    frames: np.ndarray
    score: np.ndarray
    anchor: str
    pairs: list[dict]
    prior_draws: float
    n_boot: int
    seed: int
    method: str = ("maximum-likelihood Bradley-Terry, draws as half points, Elo scale 400 (Ordo/BayesElo); "
                   "prior virtual draws per pair; 95% percentile bootstrap over each pair's frames")
    extra: dict = field(default_factory=dict)
    boots: np.ndarray | None = None  # (n_boot, K) resampled ratings

    def steps(self) -> list[dict]:
        """Neighbours in Elo order (weakest first): ``{"lower", "upper",
        "gap", "ci95"}``, the gap's interval from the bootstrap (NaN without)."""
        order = np.argsort(self.elo, kind="stable")
        out = []
        for lo, hi in zip(order[:-1].tolist(), order[1:].tolist()):
            if self.boots is not None and len(self.boots):
                ci = np.percentile(self.boots[:, hi] - self.boots[:, lo], [2.5, 97.5])
            else:
                ci = (math.nan, math.nan)
            out.append({"lower": self.players[lo], "upper": self.players[hi],
                        "gap": float(self.elo[hi] - self.elo[lo]), "ci95": [float(ci[0]), float(ci[1])]})
        return out

    def rating(self, name: str) -> float:
        return float(self.elo[self.players.index(name)])

    def to_json(self) -> dict:
        return {
            "players": [{"spec": p, "elo": float(self.elo[k]), "ci95": [float(self.ci95[k, 0]), float(self.ci95[k, 1])],
                         "frames": int(self.frames[k]), "score": float(self.score[k])}
                        for k, p in enumerate(self.players)],
            "steps": self.steps(), "pairs": self.pairs, "anchor": self.anchor, "prior_draws": self.prior_draws, "n_boot": self.n_boot,
            "seed": self.seed, "method": self.method,
        }


def pair_counts(games: Iterable[tuple[str, str, float]], players: Sequence[str]) -> np.ndarray:
    """(K, K, 3) counts: ``c[i, j] = (wins, draws, losses)`` of i against j,
    for i < j (the lower triangle stays 0), from (a, b, score of a) triples."""
    index = {p: k for k, p in enumerate(players)}
    c = np.zeros((len(players), len(players), 3), dtype=np.int64)
    for a, b, s in games:
        if a not in index or b not in index:
            raise ValueError(f"a frame names a player not in the list: {a if a not in index else b!r}")
        i, j = index[a], index[b]
        if i == j:
            raise ValueError(f"a frame of {a!r} against itself")
        s = float(s)
        if s not in (0.0, 0.5, 1.0):
            raise ValueError(f"a frame's score must be 0, 0.5 or 1, got {s}")
        if i > j:
            i, j, s = j, i, 1.0 - s
        c[i, j, 0 if s == 1.0 else (1 if s == 0.5 else 2)] += 1
    return c


def _connected(K: int, ii: np.ndarray, jj: np.ndarray) -> bool:
    seen = {0}
    todo = [0]
    adj: dict[int, list[int]] = {k: [] for k in range(K)}
    for a, b in zip(ii.tolist(), jj.tolist()):
        adj[a].append(b)
        adj[b].append(a)
    while todo:
        for m in adj[todo.pop()]:
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return len(seen) == K


def _fit(K: int, anchor: int, ii: np.ndarray, jj: np.ndarray, s: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Ratings (natural log-odds units, anchor 0) maximising the log-likelihood
    of score s of i over n frames on each pair (ii, jj)."""
    free = np.array([k for k in range(K) if k != anchor], dtype=np.int64)
    theta = np.zeros(K)
    diag_i = np.concatenate([ii * K + ii, jj * K + jj])
    off_i = np.concatenate([ii * K + jj, jj * K + ii])

    def loglik(th):
        d = th[ii] - th[jj]
        # log sigmoid(d) = -log1p(exp(-d)), stably
        return float(np.sum(-s * np.logaddexp(0.0, -d) - (n - s) * np.logaddexp(0.0, d)))

    ll = loglik(theta)
    for _ in range(200):
        d = theta[ii] - theta[jj]
        p = 1.0 / (1.0 + np.exp(-d))
        r = s - n * p
        w = n * p * (1.0 - p)
        g = np.bincount(ii, r, K) - np.bincount(jj, r, K)
        H = (np.bincount(diag_i, np.concatenate([w, w]), K * K)
             - np.bincount(off_i, np.concatenate([w, w]), K * K)).reshape(K, K)
        # H is minus the Hessian (positive definite on the free ratings)
        step = np.zeros(K)
        step[free] = np.linalg.solve(H[np.ix_(free, free)], g[free])
        t = 1.0
        while True:
            cand = theta + t * step
            lc = loglik(cand)
            if lc >= ll - 1e-12 or t < 1e-8:
                break
            t *= 0.5
        theta, ll_old, ll = cand, ll, lc
        if np.max(np.abs(t * step)) < 1e-10 or abs(ll - ll_old) < 1e-13 * max(1.0, abs(ll)):
            break
    return theta


def fit_elo(games: Iterable[tuple[str, str, float]], players: Sequence[str] | None = None, *,
            anchor: str | None = None, prior_draws: float = DEFAULT_PRIOR_DRAWS, n_boot: int = N_BOOT,
            seed: int = 0) -> EloFit:
    """Fit Elo ratings to frame results (module docstring).

    Args:
        games: (a, b, score of a) per frame, score 1 / 0.5 / 0.
        players: the names, in the order to report them (default: as they
            first appear in ``games``).
        anchor: the player fixed at 0 (default ``"random"`` if it plays, else
            the first player).
        prior_draws: virtual drawn frames added to each pair that played (> 0).
        n_boot: bootstrap resamples for the 95 % intervals (0: none; the
            intervals are then NaN).
        seed: seeds the bootstrap.

    Raises:
        ValueError: fewer than 2 players, a player without frames, players
        not connected by frames, an unknown anchor, prior_draws <= 0.
    """
    games = list(games)
    if players is None:
        players = []
        for a, b, _ in games:
            for p in (a, b):
                if p not in players:
                    players.append(p)
    players = [str(p) for p in players]
    K = len(players)
    if K < 2:
        raise ValueError(f"an Elo fit needs at least 2 players, got {K}")
    if len(set(players)) != K:
        raise ValueError("player names must be distinct")
    if not (math.isfinite(prior_draws) and prior_draws > 0):
        raise ValueError(f"prior_draws must be a number > 0 (it keeps perfect records finite), got {prior_draws}")
    if int(n_boot) < 0:
        raise ValueError(f"n_boot must be >= 0, got {n_boot}")
    if anchor is None:
        anchor = "random" if "random" in players else players[0]
    if anchor not in players:
        raise ValueError(f"the anchor {anchor!r} is not one of the players")
    a_idx = players.index(anchor)
    c = pair_counts(games, players)
    n_pair = c.sum(axis=2)
    frames = n_pair.sum(axis=0) + n_pair.sum(axis=1)
    if np.any(frames == 0):
        raise ValueError(f"player {players[int(np.flatnonzero(frames == 0)[0])]!r} has played no frame")
    ii, jj = np.nonzero(n_pair)
    if not _connected(K, ii, jj):
        raise ValueError("the players are not connected by the frames played (no frame links one group to the other)")
    wdl = c[ii, jj].astype(np.float64)  # (P, 3)
    npairs = wdl.sum(axis=1)

    def ratings(w):
        s = w[:, 0] + 0.5 * w[:, 1] + 0.5 * prior_draws
        n = w.sum(axis=1) + prior_draws
        return _fit(K, a_idx, ii, jj, s, n) * _NAT

    elo = ratings(wdl)
    if n_boot:
        rng = np.random.default_rng([int(seed), _PURPOSE])
        boots = np.empty((int(n_boot), K))
        draws = rng.multinomial(npairs.astype(np.int64), wdl / npairs[:, None], size=(int(n_boot), npairs.size))
        for b in range(int(n_boot)):
            boots[b] = ratings(draws[b].astype(np.float64))
        ci = np.percentile(boots, [2.5, 97.5], axis=0).T
    else:
        boots = None
        ci = np.full((K, 2), np.nan)
    pts = np.zeros(K)
    for (i, j), w in zip(zip(ii.tolist(), jj.tolist()), wdl):
        pts[i] += w[0] + 0.5 * w[1]
        pts[j] += w[2] + 0.5 * w[1]
    pairs = [{"a": players[i], "b": players[j], "frames": int(w.sum()), "wins": int(w[0]), "draws": int(w[1]),
              "losses": int(w[2]), "score": float((w[0] + 0.5 * w[1]) / w.sum())}
             for (i, j), w in zip(zip(ii.tolist(), jj.tolist()), wdl)]
    return EloFit(players, elo, ci, frames.astype(np.int64), pts / frames, anchor, pairs, float(prior_draws),
                  int(n_boot), int(seed), boots=boots)
