"""The taught player: a network that names the red and the pocket it plays
and adjusts the shot, taught by the planner (issue 12's ``taught`` preset).

Why this network and not the paper's: a pot needs the cue angle right to a
fraction of a degree, which a network regressing (power, o2, o3) from 75
coordinates does not learn in a few hundred thousand shots. Here the
geometry is computed, not learned: for every red on the table and every
pocket, the planner's shot table (``planner.geometry``) gives the ghost-ball
cue angle, the cut, the distances, the pocket window's half-width, whether
the paths are clear, and the chance the pot succeeds under the cue's noise.
The network scores the ``TOP_K`` most promising of those candidates with one
small MLP shared by all of them (the same weights for every red and pocket:
it treats the reds as a set) and predicts, per candidate, a correction of
the cue angle (within ``MAX_DPHI``: throw, which the ghost ball ignores) and
the power. It plays the best-scored candidate: cue angle = ghost-ball angle
+ correction, its power; the shot played is drawn about that with the
exploration of the paper's players (``exploration.Exploration``: rank and
confidence).

Learning, the paper's schemes: a shot that scored (positive) is its own
target (the candidate it was aimed at, the angle and power played); with
negative / negative-neutral reinforcement, a failed shot's target is the
planner's (teacher mode), when the planner plays a pot. A target is learned
as one step of Adam on the cross-entropy of the candidate choice plus the
squared errors of the correction and the power, then (``replay_size`` > 0)
``replay_steps`` minibatches of past targets.

A row's output is computed for that row alone, so a game plays the same in
any batch. Weights files and checkpoints are the project's (safetensors +
JSON); ``NetworkPlayer.from_weights`` builds this player when the config's
network kind is ``candidates``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..configs import ConfigError, from_dict, to_dict
from ..encodings import Balls, encode_shots
from .config import NetworkPlayerConfig, NetworkSection
from .network_player import NetworkPlayer
from .noise import SIGMA_PHI
from .players import Transition
from .reinforcement import Update, target_source

__all__ = ["TaughtPlayer", "CandidateNet", "CandidateNetConfig", "CandidateFeatures", "TOP_K", "N_FEATURES"]

TOP_K = 24                     # candidates scored per table (the most promising by the geometric estimate)
N_FEATURES = 24
MAX_DPHI = math.radians(3.0)   # rad, the largest correction of the ghost-ball angle
_N_POCKETS = 6


# ---------------------------------------------------------------- features


class CandidateFeatures:
    """The candidates of a batch of tables and their features, from the planner's geometry."""

    def __init__(self, table: str = "pool-7ft", max_speed: float = 6.0):
        from .planner import Planner, PlannerConfig

        self.planner = Planner(PlannerConfig(teacher=True, table=table, max_speed=max_speed))
        t = self.planner.model.table
        self.width, self.length = t.width, t.length
        self.pockets = np.asarray(t.pockets[:, :2], dtype=np.float64)

    def __call__(self, balls: list[Balls]):
        """X (B, K, F) float32, mask (B, K) bool (a real candidate), phi (B, K)
        ghost-ball cue angles (rad), red (B, K) and pocket (B, K) indices (-1: none),
        and the tables as the planner holds them (for simulating candidates)."""
        from .planner import geometry as geo

        base = self.planner._base(balls)
        _, tab = self.planner.geometry(base)
        pos, _, _, on = base
        B = len(balls)
        X = np.zeros((B, TOP_K, N_FEATURES), dtype=np.float32)
        mask = np.zeros((B, TOP_K), dtype=bool)
        phi = np.zeros((B, TOP_K))
        red = np.full((B, TOP_K), -1, dtype=np.int64)
        pocket = np.full((B, TOP_K), -1, dtype=np.int64)
        for b in range(B):
            flat = tab[b].reshape(-1, geo.N_COLS)
            valid = (flat[:, geo.C_L1] > 0) & (flat[:, geo.C_COSCUT] >= self.planner.min_cos_cut)
            idx = np.flatnonzero(valid)
            idx = idx[np.argsort(-flat[idx, geo.C_PROB], kind="stable")][:TOP_K]
            n = idx.size
            if n == 0:
                continue
            f = flat[idx]
            j, k = idx // _N_POCKETS, idx % _N_POCKETS
            mask[b, :n] = True
            phi[b, :n] = f[:, geo.C_PHI]
            red[b, :n], pocket[b, :n] = j, k
            x = X[b, :n]
            x[:, 0] = f[:, geo.C_PROB]
            x[:, 1] = f[:, geo.C_COSCUT]
            x[:, 2] = f[:, geo.C_L1] / self.length
            x[:, 3] = f[:, geo.C_L2] / self.length
            x[:, 4] = np.degrees(f[:, geo.C_HALF]) / 5.0
            x[:, 5] = f[:, geo.C_CLEAR]
            x[:, 6] = np.clip(f[:, geo.C_GAIN] / 20.0, -5.0, 5.0)
            x[np.arange(n), 7 + k] = 1.0
            x[:, 13] = on[b].sum() / 15.0
            x[:, 14] = pos[b, 0, 0] / self.width
            x[:, 15] = pos[b, 0, 1] / self.length
            x[:, 16] = pos[b, 1 + j, 0] / self.width
            x[:, 17] = pos[b, 1 + j, 1] / self.length
            x[:, 18] = 1.0 if n == 1 else 0.0
            x[:, 19] = np.arange(n) / TOP_K  # the geometric estimate's order
            x[:, 20:24] = self._scratch(pos[b, 0], f[:, geo.C_AIM], f[:, geo.C_PHI], pos[b, 1 + j])
        return X, mask, phi, red, pocket, base

    def first_safe(self, base, order, power, angle, red, max_speed: float, spread: float) -> np.ndarray:
        """Of each table's candidates in ``order`` (B, L) (-1: none), the first
        whose shot (``power``, ``angle`` (B, K)) pots its red and keeps the white
        on the table when played as meant and ``spread`` rad to either side,
        else the first that keeps the white in all three, else the first: its
        index into the K candidates, (B,). One ``simulate_batch`` for all."""
        from ..physics import POCKETED, simulate_batch

        B, L = order.shape
        tab, slot = np.nonzero(order >= 0)
        c = order[tab, slot]
        turn = np.array([0.0, spread, -spread])
        n = tab.size
        if n == 0:  # no table has a candidate: nothing to check
            return order[:, 0].copy()
        strikes = np.zeros((n, 3, 5))
        strikes[:, :, 0] = (power[tab, c] * max_speed)[:, None]
        strikes[:, :, 1] = np.degrees(angle[tab, c][:, None] + turn[None, :]) % 360.0
        res = simulate_batch(self.planner.model.table, self.planner._states(base, np.repeat(tab, 3)),
                             strikes.reshape(-1, 5), 0, validate=False)
        motion = res.state.motion.reshape(n, 3, -1)
        white_ok = (motion[:, :, 0] != POCKETED).all(axis=1)
        red_in = motion[np.arange(n), 0, 1 + red[tab, c]] == POCKETED
        rank = np.where(white_ok & red_in, 0, np.where(white_ok, 1, 2)) * L + slot  # best first, then the net's order
        best = np.full(B, np.iinfo(np.int64).max)
        np.minimum.at(best, tab, rank)
        choice = order[:, 0].copy()
        has = best < np.iinfo(np.int64).max
        choice[has] = order[np.flatnonzero(has), best[has] % L]
        return choice

    def _scratch(self, white, aim, phi, red) -> np.ndarray:
        """Where the white heads after the contact, against the pockets: for the
        stun line (the tangent, perpendicular to the red's direction) and the
        follow line (the red's direction), the best alignment (cosine) with a
        pocket ahead and that pocket's distance (in table lengths). The white's
        risk of a pocket, which the ghost ball alone does not show."""
        from ..physics import BallParams

        R = BallParams().R
        e = np.stack([np.cos(aim), np.sin(aim)], axis=1)             # the red's direction
        d = np.stack([np.cos(phi), np.sin(phi)], axis=1)             # the white's travel to the ghost ball
        g = red - 2.0 * R * e                                        # the ghost ball
        tan = d - np.sum(d * e, axis=1, keepdims=True) * e
        norm = np.linalg.norm(tan, axis=1, keepdims=True)
        tan = np.where(norm > 1e-9, tan / np.maximum(norm, 1e-12), e)
        out = np.zeros((aim.shape[0], 4), dtype=np.float32)
        for col, line in ((0, tan), (2, e)):
            v = self.pockets[None, :, :] - g[:, None, :]              # (n, 6, 2)
            dist = np.linalg.norm(v, axis=2)
            cos = np.sum(v * line[:, None, :], axis=2) / np.maximum(dist, 1e-9)
            k = np.argmax(cos, axis=1)
            rows = np.arange(aim.shape[0])
            out[:, col] = cos[rows, k]
            out[:, col + 1] = dist[rows, k] / self.length
        return out


# ---------------------------------------------------------------- the network


@dataclass(frozen=True)
class CandidateNetConfig:
    """Sizes and learning of the candidate scorer (weights files record it as their ``network``)."""

    n_features: int = N_FEATURES
    hidden: tuple[int, ...] = (64, 64)
    learning_rate: float = 1e-3
    seed: int = 0
    activation: str = "tanh"
    kind: str = "candidates"

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.n_features != N_FEATURES or self.kind != "candidates":
            raise ConfigError(f"a candidate scorer has {N_FEATURES} features and kind 'candidates', got "
                             f"{self.n_features!r} and {self.kind!r}")
        # the bounds of hidden, learning_rate and activation are the player config's, checked there
        NetworkSection(kind="candidates", hidden=self.hidden, learning_rate=self.learning_rate,
                       activation=self.activation)

    def to_dict(self) -> dict:
        return to_dict(self)

    @classmethod
    def from_dict(cls, d, where: str = "network config") -> "CandidateNetConfig":
        return from_dict(cls, d, where=where, complete=True)


@dataclass
class CandidateNet:
    """The shared MLP over candidates: features (F,) -> (logit, correction, power); Adam."""

    config: CandidateNetConfig
    updates: int = 0
    params: list[np.ndarray] = field(init=False, repr=False)

    BETAS = (0.9, 0.999)
    EPS = 1e-8

    def __post_init__(self) -> None:
        sizes = (self.config.n_features, *self.config.hidden, 3)
        rng = np.random.default_rng([int(self.config.seed), 0x7A06])
        self.params = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            bound = math.sqrt(6.0 / (a + b))
            self.params += [rng.uniform(-bound, bound, (a, b)).astype(np.float32), np.zeros(b, dtype=np.float32)]
        self.m = [np.zeros_like(p) for p in self.params]
        self.v = [np.zeros_like(p) for p in self.params]
        self._act = np.tanh if self.config.activation == "tanh" else (lambda z: 1.0 / (1.0 + np.exp(-z)))

    def _forward(self, X: np.ndarray, keep: bool = False):
        """Outputs (..., 3) of rows X (..., F); with ``keep`` the layers' activations too."""
        h = X.astype(np.float32)
        acts = [h]
        L = len(self.params) // 2
        for k in range(L):
            z = h @ self.params[2 * k] + self.params[2 * k + 1]
            h = z if k == L - 1 else self._act(z)
            acts.append(h)
        return (h, acts) if keep else h

    def outputs(self, X: np.ndarray, mask: np.ndarray):
        """Per table alone (a row never depends on its batch): logits (masked to
        -inf), corrections (rad) and powers, each (B, K)."""
        B = X.shape[0]
        out = np.empty((B, X.shape[1], 3), dtype=np.float32)
        for b in range(B):
            out[b] = self._forward(X[b])
        logits = np.where(mask, out[..., 0], -np.inf)
        return logits, MAX_DPHI * np.tanh(out[..., 1]), 1.0 / (1.0 + np.exp(-out[..., 2]))

    def step(self, X, mask, target, dphi, power, weight_choice: float = 1.0) -> float:
        """One Adam step on targets: for table i, candidate ``target[i]`` with
        correction ``dphi[i]`` (rad) and ``power[i]``. Loss: cross-entropy of the
        choice + squared errors of the correction (in units of MAX_DPHI) and the power."""
        N, K, F = X.shape
        out, acts = self._forward(X.reshape(N * K, F), keep=True)
        out = out.reshape(N, K, 3)
        logits = np.where(mask, out[..., 0], -1e30)
        logits = logits - logits.max(axis=1, keepdims=True)
        p = np.exp(logits) * mask
        p /= p.sum(axis=1, keepdims=True)
        rows = np.arange(N)
        loss_ce = -np.log(np.maximum(p[rows, target], 1e-12))
        th = np.tanh(out[rows, target, 1])
        e_dphi = th - np.clip(dphi / MAX_DPHI, -0.999, 0.999)
        pw = 1.0 / (1.0 + np.exp(-out[rows, target, 2]))
        e_pow = pw - power
        loss = float(np.sum(weight_choice * loss_ce + 0.5 * e_dphi ** 2 + 0.5 * e_pow ** 2))
        g = np.zeros_like(out)
        g[..., 0] = weight_choice * (p - np.eye(K, dtype=np.float32)[target]) * mask
        g[rows, target, 1] = e_dphi * (1.0 - th ** 2)
        g[rows, target, 2] = e_pow * pw * (1.0 - pw)
        grad = g.reshape(N * K, 3).astype(np.float32) / N
        grads = []
        L = len(self.params) // 2
        for k in range(L - 1, -1, -1):
            a_prev = acts[k]
            grads.append((a_prev.T @ grad, grad.sum(axis=0)))
            if k > 0:
                grad = grad @ self.params[2 * k].T
                h = acts[k]
                grad = grad * ((1.0 - h * h) if self.config.activation == "tanh" else h * (1.0 - h))
        flat = [x for pair in reversed(grads) for x in pair]
        self.updates += 1
        b1, b2 = self.BETAS
        lr = self.config.learning_rate * math.sqrt(1 - b2 ** self.updates) / (1 - b1 ** self.updates)
        for prm, gr, m, v in zip(self.params, flat, self.m, self.v):
            m *= b1
            m += (1 - b1) * gr
            v *= b2
            v += (1 - b2) * gr * gr
            prm -= (lr * m / (np.sqrt(v) + self.EPS)).astype(np.float32)
        return loss

    def tensors(self) -> dict[str, np.ndarray]:
        out = {}
        for i, (prm, m, v) in enumerate(zip(self.params, self.m, self.v)):
            out[f"model.p{i}"] = prm.copy()
            out[f"adam.m{i}"] = m.copy()
            out[f"adam.v{i}"] = v.copy()
        return out

    def load_tensors(self, tensors: dict[str, np.ndarray], *, source: str = "weights") -> None:
        for i, prm in enumerate(self.params):
            key = f"model.p{i}"
            if key not in tensors or tuple(np.shape(tensors[key])) != prm.shape:
                raise ValueError(f"{source} has no tensor {key!r} of shape {prm.shape}: it was not written for "
                                 "this network")
        for i in range(len(self.params)):
            self.params[i][...] = tensors[f"model.p{i}"]
            if f"adam.m{i}" in tensors:
                self.m[i][...] = tensors[f"adam.m{i}"]
                self.v[i][...] = tensors[f"adam.v{i}"]


# ---------------------------------------------------------------- learning


class CandidateReinforcement:
    """The paper's schemes on candidate targets, with replay (module docstring)."""

    def __init__(self, net: CandidateNet, config: NetworkPlayerConfig, rng: np.random.Generator,
                 features: CandidateFeatures):
        from .expert import make_expert

        r = config.reinforcement
        self.net, self.method, self.features = net, r.method, features
        self.expert = make_expert(config.expert, config.max_speed, config.table)
        self.replay_size, self.replay_steps, self.replay_batch = r.replay_size, r.replay_steps, r.replay_batch
        self.replay_targets = r.replay_targets
        self.rng = rng
        self.expert_calls = 0
        self.replay_count = 0
        self._X = np.zeros((self.replay_size, TOP_K, N_FEATURES), dtype=np.float16)
        self._mask = np.zeros((self.replay_size, TOP_K), dtype=bool)
        self._t = np.zeros((self.replay_size, 3), dtype=np.float32)  # target index, correction, power

    def targets(self, t: Transition):
        """Per row: (source, X, mask, target index, correction, power) or (None, ...) when nothing is learned."""
        rewards = np.asarray(t.rewards, dtype=np.float64)
        X, mask, phi, red, pocket, _ = self.features(list(t.balls))
        sources = [target_source(self.method, float(r)) for r in rewards]
        want = [i for i, s in enumerate(sources) if s == "expert"]
        plan = None
        if want:
            self.expert_calls += len(want)
            plan = self.expert.plans([t.balls[i] for i in want]) if hasattr(self.expert, "plans") else None
        from ..encodings import decode_actions

        power, angle = decode_actions(t.actions, "vector")
        out = []
        for i, s in enumerate(sources):
            if s is None or not mask[i].any():
                out.append(None)
                continue
            if s == "played":
                d = (angle[i] - phi[i] + math.pi) % (2 * math.pi) - math.pi
                d = np.where(mask[i], np.abs(d), np.inf)
                c = int(np.argmin(d))  # the candidate the shot was aimed at
                corr = float((angle[i] - phi[i, c] + math.pi) % (2 * math.pi) - math.pi)
                if abs(corr) > MAX_DPHI:
                    out.append(None)  # it scored, but not as a pot of a candidate: nothing to learn
                    continue
                out.append((s, c, corr, float(power[i])))
                continue
            if plan is None:
                out.append(None)
                continue
            q = want.index(i)
            hit = np.flatnonzero(mask[i] & (red[i] == plan.red[q]) & (pocket[i] == plan.pocket[q]))
            if plan.kind[q] != 0 or hit.size == 0:  # the planner plays no pot the candidates hold
                out.append(None)
                continue
            c = int(hit[0])
            corr = float((plan.angle[q] - phi[i, c] + math.pi) % (2 * math.pi) - math.pi)
            out.append((s, c, float(np.clip(corr, -MAX_DPHI, MAX_DPHI)), float(plan.power[q])))
        return X, mask, out

    def learn(self, t: Transition) -> list[Update]:
        """Each target, in table order: one step on it together with
        ``replay_batch - 1`` past targets drawn from the buffer (with replay), or
        on it alone; then ``replay_steps - 1`` more steps on past targets."""
        X, mask, targets = self.targets(t)
        updates = []
        for i, tg in enumerate(targets):
            if tg is None:
                updates.append(Update(None, float("nan")))
                continue
            source, c, corr, pw = tg
            stored = self.replay_size > 0 and (self.replay_targets == "all" or
                                               source == ("played" if self.replay_targets == "positive" else "expert"))
            Xs, ms, ts = X[i:i + 1], mask[i:i + 1], np.array([[c, corr, pw]], dtype=np.float32)
            past = min(self.replay_count, self.replay_size)
            if stored and past >= 1:
                j = self.rng.integers(0, past, self.replay_batch - 1)
                Xs = np.concatenate([Xs, self._X[j].astype(np.float32)])
                ms = np.concatenate([ms, self._mask[j]])
                ts = np.concatenate([ts, self._t[j]])
            loss = self._step(Xs, ms, ts)
            replayed = Xs.shape[0] - 1
            if stored:
                k = self.replay_count % self.replay_size
                self._X[k], self._mask[k], self._t[k] = X[i], mask[i], (c, corr, pw)
                self.replay_count += 1
                for _ in range(self.replay_steps - 1):
                    j = self.rng.integers(0, min(self.replay_count, self.replay_size), self.replay_batch)
                    self._step(self._X[j].astype(np.float32), self._mask[j], self._t[j])
                    replayed += self.replay_batch
            updates.append(Update(source, loss, replayed))
        return updates

    def _step(self, X, mask, t) -> float:
        return self.net.step(X, mask, t[:, 0].astype(np.int64), t[:, 1], t[:, 2])

    def replay_arrays(self) -> dict[str, np.ndarray]:
        if self.replay_size == 0:
            return {}
        return {"replay.X": self._X, "replay.mask": self._mask, "replay.t": self._t}

    def load_replay(self, arrays: dict[str, np.ndarray], count: int) -> None:
        if self.replay_size == 0:
            return
        for key, mine in (("replay.X", self._X), ("replay.mask", self._mask), ("replay.t", self._t)):
            got = arrays.get(key)
            if got is None or got.shape != mine.shape:
                raise ValueError("checkpoint replay buffer does not match this run's replay size")
            mine[...] = got
        self.replay_count = int(count)


# ---------------------------------------------------------------- the player


class TaughtPlayer(NetworkPlayer):
    """A network player whose network scores candidate pots (module docstring)."""

    needs_balls = True

    def _check(self, config, learner) -> None:
        if config.action != "vector":
            raise ValueError("the candidate network plays the vector action encoding")

    def _build_learning(self, config, learner, seed) -> None:
        # The scorer's products are small: BLAS threads cost more than they bring, and they fight
        # the simulator's threads for the cores (3x slower steps measured on 2 cores).
        from threadpoolctl import threadpool_limits

        threadpool_limits(1, user_api="blas")
        self.features = CandidateFeatures(config.table, config.max_speed)
        if self.learning:
            rng = np.random.default_rng(None if seed is None else [int(seed), 0xEE])
            self.reinforcement = CandidateReinforcement(learner, config, rng, self.features)
        self.needs_balls = True

    @classmethod
    def new_learner(cls, config: NetworkPlayerConfig, seed: int) -> CandidateNet:
        n = config.network
        return CandidateNet(CandidateNetConfig(hidden=n.hidden, learning_rate=n.learning_rate, seed=int(seed),
                                               activation=n.activation))

    @classmethod
    def learner_from_weights(cls, arrays: dict, info: dict, where: str) -> CandidateNet:
        try:
            net = CandidateNet(CandidateNetConfig.from_dict(info["network"], where=where))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"{where} has an invalid network config ({exc})") from None
        net.load_tensors(arrays, source=where)
        return net

    def mean_shots(self, obs, balls):
        """The best-scored candidate (with ``lookahead``, when playing: the first of
        the best few whose shot keeps the white on the table, simulated as meant
        and a cue-angle noise either side): its ghost-ball angle + correction, its power."""
        if balls is None:
            raise ValueError("the taught player needs the ball positions of every table")
        X, mask, phi, red, _, base = self.features(list(balls))
        logits, dphi, power = self.learner.outputs(X, mask)
        angles = np.mod(phi + dphi, 2 * math.pi)
        # the check is for play: learning, the network plays its own choice (what its targets correct)
        look = 0 if self.learning else self.config.network.lookahead
        if look > 0:  # the network's best few, checked by one nominal simulation each
            order = np.argsort(-logits, axis=1, kind="stable")[:, :look]
            order = np.where(np.take_along_axis(mask, order, axis=1), order, -1)
            spread = max(self.rank, 0.5) * SIGMA_PHI  # the cue angle's noise at the player's rank (at least half a unit)
            c = np.maximum(self.features.first_safe(base, order, power, angles, red, self.max_speed, spread), 0)
        else:
            c = np.argmax(logits, axis=1)
        rows = np.arange(len(balls))
        angle = angles[rows, c]
        pw = power[rows, c].astype(np.float64)
        none = ~mask.any(axis=1)
        if none.any():  # no candidate at all: the paper's expert's shot
            from .expert import Expert

            ex = Expert(max_speed=self.max_speed)
            for i in np.flatnonzero(none):
                pw[i], angle[i] = ex.action(balls[i], "angle") * (1.0, 2 * math.pi)
        return pw, angle

    def learn_rows(self, t: Transition) -> list[Update]:
        return self.reinforcement.learn(t)
