"""The env as other libraries use it: Gymnasium's make with a layout, SB3's
env checker without warnings, image policies, and the SB3 VecEnv adapter
over the native vector env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import cuelearn.env  # noqa: F401  (registers cuelearn/Pool-v0)
from cuelearn.env import PoolVectorEnv


def test_make_takes_a_layout():
    rack = gym.make("cuelearn/Pool-v0").reset(seed=1)[0]
    again = gym.make("cuelearn/Pool-v0").reset(seed=2)[0]
    rand = gym.make("cuelearn/Pool-v0", layout="random").reset(seed=1)[0]
    assert np.array_equal(rack, again)        # the rack does not depend on the seed
    assert not np.array_equal(rack, rand)     # a random layout does


def test_symmetric_actions_decode_as_the_unit_box():
    plain = gym.make("cuelearn/Pool-v0", layout="random")
    sym = gym.make("cuelearn/Pool-v0", layout="random", symmetric_actions=True)
    assert (sym.action_space.low == -1).all() and (sym.action_space.high == 1).all()
    a = np.array([0.375, 0.875, 0.25], dtype=np.float32)  # 2a - 1 exact in binary: the same shot to the bit
    plain.reset(seed=3)
    sym.reset(seed=3)
    o1, r1, *_ , i1 = plain.step(a)
    o2, r2, *_ , i2 = sym.step(2 * a - 1)
    assert (i1["power"], i1["angle"]) == (i2["power"], i2["angle"])
    assert r1 == r2 and np.array_equal(o1, o2)


def test_gray_with_a_channel_axis():
    env = gym.make("cuelearn/Pool-v0", observation="gray-hwc")
    gray = gym.make("cuelearn/Pool-v0", observation="gray")
    o, _ = env.reset(seed=0)
    g, _ = gray.reset(seed=0)
    assert o.shape == (128, 256, 1) and o.dtype == np.uint8 and env.observation_space.shape == (128, 256, 1)
    assert np.array_equal(o[..., 0], g)
    v = PoolVectorEnv(2, observation="gray-hwc")
    assert v.reset(seed=0)[0].shape == (2, 128, 256, 1)


sb3 = pytest.importorskip("stable_baselines3")


def test_sb3_env_checker_has_nothing_to_say():
    from stable_baselines3.common.env_checker import check_env

    for kw in ({"symmetric_actions": True}, {"symmetric_actions": True, "observation": "gray-hwc"}):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(gym.make("cuelearn/Pool-v0", layout="random", **kw))
        assert not [str(w.message) for w in caught], kw
    with warnings.catch_warnings(record=True) as caught:  # the default [0, 1] box: SB3 says so
        warnings.simplefilter("always")
        check_env(gym.make("cuelearn/Pool-v0", layout="random"))
    assert any("symmetric and normalized" in str(w.message) for w in caught)


def test_the_adapter_is_the_native_vector_env_under_sb3s_protocol():
    from cuelearn.env.sb3 import PoolSB3VecEnv

    venv = PoolSB3VecEnv(4, seed=5, layout="random", max_shots=3, symmetric_actions=True)
    ref = PoolVectorEnv(4, layout="random", max_shots=3, symmetric_actions=True)
    obs = venv.reset()
    ref_obs, _ = ref.reset(seed=5)
    assert np.array_equal(obs, ref_obs)
    rng = np.random.default_rng(0)
    ended = 0
    for step in range(7):
        act = rng.uniform(-1, 1, (4, 3)).astype(np.float32)
        venv.step_async(act)
        obs, rew, done, infos = venv.step_wait()
        r_obs, r_rew, term, trunc, _ = ref.step(act)
        np.testing.assert_array_equal(rew, r_rew.astype(np.float32))
        for i in range(4):
            if done[i]:
                ended += 1
                np.testing.assert_array_equal(infos[i]["terminal_observation"], r_obs[i])
                assert infos[i]["TimeLimit.truncated"] == bool(trunc[i] and not term[i])
        if done.any():
            r_obs, _ = ref.reset(options={"reset_mask": np.asarray(term) | np.asarray(trunc)})
        np.testing.assert_array_equal(obs, r_obs)
    assert ended >= 4  # every table's 3-shot game ended and restarted at once
    assert venv.get_attr("num_envs") == [4] * 4


def test_ppo_learns_on_the_adapter_and_an_image_policy_builds():
    from stable_baselines3 import PPO

    from cuelearn.env.sb3 import PoolSB3VecEnv

    venv = PoolSB3VecEnv(4, seed=0, layout="random", symmetric_actions=True)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0, verbose=0)
    model.learn(64)
    act, _ = model.predict(venv.reset(), deterministic=True)
    assert act.shape == (4, 3)
    images = PoolSB3VecEnv(2, seed=0, observation="gray-hwc", symmetric_actions=True)
    PPO("CnnPolicy", images, n_steps=8, batch_size=16, n_epochs=1, seed=0, verbose=0)  # accepts the image space
