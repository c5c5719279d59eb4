"""The native vector environment: N tables stepped by one ``simulate_batch`` call.

``gymnasium.make_vec("cuelearn/Pool-v0", num_envs=N,
vectorization_mode="vector_entry_point", ...)`` builds a
:class:`PoolVectorEnv`. Sub-env ``i`` is a ``PoolGame`` with its own
``np_random``; a step decodes the N actions, simulates every table that is
not being reset in one ``simulate_batch`` call (parallel over tables, no
event logs), and hands each table's result to ``game.apply``, the very rules
the single env uses. Observations, rewards, flags and infos are therefore
identical to N single ``PoolEnv`` in a ``SyncVectorEnv`` with the same seeds
(``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``, as Gymnasium does);
``tests/test_env.py`` checks it.

Autoreset: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default, declared in
``metadata["autoreset_mode"]``): the step after a sub-env terminates or
truncates resets it, ignores its action and returns its first observation
with reward 0, both flags False and the reset's info.
``reset(options={"reset_mask": mask})`` resets only the masked sub-envs.
Infos follow the vector convention: ``info[key]`` an array over sub-envs and
``info["_" + key]`` the mask of sub-envs that set it.
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..game import PoolGame
from ..physics import BallState, simulate_batch
from .encodings import ACTIONS, OBSERVATIONS, ActionEncoding, ObservationEncoding
from .pool_env import METADATA, reset_info, resolve_layout, step_info

__all__ = ["PoolVectorEnv"]


def _batch_infos(env_infos: list[dict]) -> dict:
    """The vector info dict of per-sub-env infos: what ``VectorEnv._add_info``
    builds when called in sub-env order (each key's array type set by the first
    sub-env that has the key, ``"_" + key`` the mask), one key at a time
    instead of one sub-env at a time. Flat infos only (no nested dicts)."""
    n = len(env_infos)
    keys: dict[str, None] = {}
    for d in env_infos:
        keys.update(dict.fromkeys(d))
    out: dict = {}
    for key in keys:
        present = [i for i, d in enumerate(env_infos) if key in d]
        first = env_infos[present[0]][key]
        numeric = type(first) in (int, float, bool) or isinstance(first, np.number)
        if numeric and len(present) == n:  # every sub-env has it: one conversion
            arr = np.array([d[key] for d in env_infos], dtype=type(first))
        else:
            if numeric:
                arr = np.zeros(n, dtype=type(first))
            elif isinstance(first, np.ndarray):
                arr = np.zeros((n, *first.shape), dtype=first.dtype)
            else:
                arr = np.full(n, None, dtype=object)
            for i in present:
                arr[i] = env_infos[i][key]
        mask = np.zeros(n, dtype=np.bool_)
        mask[present] = True
        out[key] = arr
        out["_" + key] = mask
    return out


class PoolVectorEnv(VectorEnv):
    """N independent games of the paper, stepped together (module docstring).

    Takes the single env's arguments plus ``num_envs``.
    """

    metadata = {**METADATA, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, observation: str = "tuples", action: str = "vector",
                 table: str = "pool-7ft", max_shots: int = 300, layout="rack", render_mode: str | None = None,
                 max_speed: float = 6.0, render_width: int = 512):
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"unknown observation {observation!r}; choose one of {', '.join(OBSERVATIONS)}")
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; choose one of {', '.join(ACTIONS)}")
        if render_mode is not None and render_mode not in METADATA["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r}; use 'rgb_array' or None")
        from ..game import layout_from_spec

        self.num_envs = int(num_envs)
        self.games = [PoolGame(table, "rack", max_shots=max_shots, max_speed=max_speed)
                      for _ in range(self.num_envs)]
        g0 = self.games[0]
        self.table = g0.table
        self.layout = layout if (isinstance(layout, str) and layout in ("rack", "random")) \
            else layout_from_spec(layout, self.table)
        self.obs_encoding = ObservationEncoding(observation, self.table)
        self.act_encoding = ActionEncoding(action)
        self.single_observation_space = self.obs_encoding.space
        self.single_action_space = self.act_encoding.space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self._view = None
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape,
                             dtype=self.single_observation_space.dtype)

    # ------------------------------------------------------------ helpers

    def _reset_one(self, i: int, seed, options: dict | None) -> dict:
        # the same seeding as gymnasium.Env.reset: a seed replaces the
        # generator; with no seed and no generator yet, a fresh random one
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        spec = (options or {}).get("layout", self.layout)
        g = self.games[i]
        g.reset(layout=resolve_layout(spec, self.table, self._rngs[i], g.params))
        self._obs[i] = self.obs_encoding.encode(g.state)
        return reset_info(g)

    @property
    def sub_np_random(self) -> tuple:
        """Each sub-env's generator (None before its first reset)."""
        return tuple(self._rngs)

    # ------------------------------------------------------------ API

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif seed is None:
            seeds = [None] * self.num_envs
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seeds as a list must have length num_envs={self.num_envs}, got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
        infos: dict = {}
        for i in range(self.num_envs):
            if mask[i]:
                infos = self._add_info(infos, self._reset_one(i, seeds[i], options), i)
                self._autoreset[i] = False
        return self._obs.copy(), infos

    def step(self, actions):
        power, angle, clipped = self.act_encoding.decode_batch(
            np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1))
        N = self.num_envs
        rewards = np.zeros(N, dtype=np.float64)
        terms = np.zeros(N, dtype=bool)
        truncs = np.zeros(N, dtype=bool)
        env_infos: list[dict | None] = [None] * N

        active = [i for i in range(N) if not self._autoreset[i]]
        for i in active:
            if self.games[i].game_over:
                raise RuntimeError(f"sub-env {i} has not been reset; call reset() first")
        if active:
            strikes = [self.games[i].strike_for(power[i], angle[i]) for i in active]
            states = [self.games[i].state for i in active]
            batch = BallState(
                states[0].ids,
                np.stack([s.pos for s in states]), np.stack([s.vel for s in states]),
                np.stack([s.spin for s in states]), np.stack([s.motion for s in states]),
                np.stack([s.pocket for s in states]))
            g0 = self.games[0]
            result = simulate_batch(self.table, batch, np.stack([s.as_array() for s in strikes]), 0,
                                    models=g0.models, params=g0.params, cue=g0.cue, validate=False)
            for j, i in enumerate(active):
                outcome = self.games[i].apply(strikes[j], result.result(j))
                rewards[i] = outcome.reward
                terms[i] = outcome.terminated
                truncs[i] = outcome.truncated
                env_infos[i] = step_info(outcome, power[i], angle[i], clipped[i])
            pos = np.stack([self.games[i].state.pos for i in active])
            motion = np.stack([self.games[i].state.motion for i in active])
            self._obs[active] = self.obs_encoding.encode_batch(pos, motion)
        for i in range(N):
            if self._autoreset[i]:
                env_infos[i] = self._reset_one(i, None, None)
        infos = _batch_infos(env_infos)
        self._autoreset = terms | truncs
        return self._obs.copy(), rewards, terms, truncs, infos

    def render(self):
        """A tuple of RGB pictures, one per sub-env (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._view is None:
            from ..render import TopView

            self._view = TopView(self.table, self.render_width, antialias=True)
        return tuple(self._view.render_rgb(g.state) for g in self.games)

    def close_extras(self, **kwargs):
        pass
