"""Tests for cuelearn.env: encodings, the single env, the native vector env, registration."""

from __future__ import annotations

import json

import itertools
import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import cuelearn.env  # noqa: F401  (registers cuelearn/Pool-v0)
from cuelearn.encodings import ACTIONS, OBSERVATIONS, ActionEncoding, ObservationEncoding
from cuelearn.env import PoolEnv, PoolVectorEnv
from cuelearn.game import BALL_IDS, Layout, PoolGame, rack_layout
from cuelearn.physics import get_table
from cuelearn.render import RED_BGR, WHITE_BGR, TopView, to_gray

T7 = get_table("pool-7ft")
W, L = T7.width, T7.length


# ---------------------------------------------------------------- encodings


def _known_state():
    """white, r1, r2 on the table; r3 potted; the other reds left out."""
    lay = Layout("pool-7ft", {"white": (0.25, 0.5), "r1": (0.5, 1.0), "r2": (0.75, 1.5), "r3": (0.4, 0.4)})
    st = lay.to_state()
    k = BALL_IDS.index("r3")
    st.motion[k] = 4
    st.pocket[k] = 2
    st.pos[k] = T7.pockets[2, :2]
    return st


def test_tuples_encoding_values():
    enc = ObservationEncoding("tuples")
    assert enc.space.shape == (75,) and enc.space.dtype == np.float32
    obs = enc.encode(_known_state())
    assert obs.shape == (75,) and obs.dtype == np.float32 and enc.space.contains(obs)
    t = obs.reshape(15, 5)
    np.testing.assert_allclose(t[0], [0.5 / W, 1.0 / L, 0, 0.25 / W, 0.5 / L], rtol=1e-6)
    np.testing.assert_allclose(t[1], [0.75 / W, 1.5 / L, 0, 0.25 / W, 0.5 / L], rtol=1e-6)
    np.testing.assert_allclose(t[2], [0, 0, 1, 0.25 / W, 0.5 / L], rtol=1e-6)  # potted: flag 1, at 0
    assert np.all(t[3:, :3] == [0, 0, 1])  # left out of the layout: off the table too
    assert np.all(t[:, 3:] == t[0, 3:])  # the white in every tuple


def test_positions_encoding_values():
    enc = ObservationEncoding("positions")
    obs = enc.encode(_known_state())
    assert obs.shape == (48,) and enc.space.contains(obs)
    p = obs.reshape(16, 3)
    np.testing.assert_allclose(p[0], [0.25 / W, 0.5 / L, 0], rtol=1e-6)  # white first
    np.testing.assert_allclose(p[1], [0.5 / W, 1.0 / L, 0], rtol=1e-6)
    np.testing.assert_allclose(p[3], [0, 0, 1])


def test_rack_positions_in_unit_box():
    for name in ("tuples", "positions"):
        enc = ObservationEncoding(name)
        obs = enc.encode(rack_layout().to_state())
        assert obs.min() >= 0 and obs.max() <= 1


def test_image_encodings():
    st = _known_state()
    bgr = ObservationEncoding("bgr").encode(st)
    gray = ObservationEncoding("gray").encode(st)
    assert bgr.shape == (128, 256, 3) and bgr.dtype == np.uint8
    assert gray.shape == (128, 256) and gray.dtype == np.uint8
    np.testing.assert_array_equal(gray, to_gray(bgr))
    v = TopView("pool-7ft")
    col, row = v.to_pixels((0.25, 0.5))
    assert tuple(bgr[int(row), int(col)]) == WHITE_BGR
    col, row = v.to_pixels((0.5, 1.0))
    assert tuple(bgr[int(row), int(col)]) == RED_BGR
    assert np.all(np.all(bgr == RED_BGR, axis=-1).sum() < 2 * 40)  # r1 and r2 only; r3 is potted


def test_encode_batch_matches_encode():
    states = [rack_layout().to_state(), _known_state()]
    pos = np.stack([s.pos for s in states])
    motion = np.stack([s.motion for s in states])
    for name in OBSERVATIONS:
        enc = ObservationEncoding(name)
        batch = enc.encode_batch(pos, motion)
        for b, s in enumerate(states):
            np.testing.assert_array_equal(batch[b], enc.encode(s))


def test_vector_action_decoding():
    enc = ActionEncoding("vector")
    assert enc.space.shape == (3,)
    for ang in (0.0, math.pi / 2, math.pi, -math.pi / 2, 2.5, -0.7):
        p, a, clipped = enc.decode(enc.encode(0.4, ang))
        assert p == pytest.approx(0.4) and not clipped
        assert math.isclose(math.cos(a), math.cos(ang), abs_tol=1e-6)
        assert math.isclose(math.sin(a), math.sin(ang), abs_tol=1e-6)
    # the sigmoid outputs are mapped to [-1, 1]: (0, 0) points to the third quadrant
    assert enc.decode([1.0, 0.0, 0.0])[1] == pytest.approx(-3 * math.pi / 4)
    assert enc.decode([1.0, 1.0, 1.0])[1] == pytest.approx(math.pi / 4)


def test_angle_action_decoding():
    enc = ActionEncoding("angle")
    assert enc.space.shape == (2,)
    assert enc.decode([0.3, 0.25]) == pytest.approx((0.3, math.pi / 2, False))


def test_action_nan_and_clipping():
    env = PoolEnv()
    env.reset(seed=0)
    for bad in ([np.nan, 0.5, 0.5], [0.5, np.inf, 0.5], [0.5, 0.5, -np.inf]):
        with pytest.raises(ValueError, match="NaN or infinite"):
            env.step(np.array(bad, np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([0.5, 0.5], np.float32))
    _, _, _, _, info = env.step(np.array([1.5, 0.5, 1.0], np.float32))
    assert info["action_clipped"] and info["power"] == 1.0
    _, _, _, _, info = env.step(np.array([0.5, 0.5, 1.0], np.float32))
    assert not info["action_clipped"]


@pytest.mark.parametrize("name, symmetric", list(itertools.product(ACTIONS, (False, True))))
def test_decode_batch_is_decode_row_by_row_bit_for_bit(name, symmetric):
    """The vector env decodes a batch at once; the single env one row at a
    time: the same bits, the same clip flags, the same error sentence."""
    enc = ActionEncoding(name, symmetric=symmetric)
    rng = np.random.default_rng(21)
    for trial in range(200):
        a = rng.uniform(-1.3, 1.3, (int(rng.integers(1, 40)), enc.size))
        edge = rng.random(a.shape) < 0.1
        a[edge] = rng.choice([0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e-300, np.nextafter(1.0, 2.0)], edge.sum())
        a = a.astype(np.float32) if trial % 2 else a
        rows = [enc.decode(r) for r in a]
        want = [np.array([r[k] for r in rows], dtype=dt) for k, dt in enumerate((np.float64, np.float64, bool))]
        for w, g in zip(want, enc.decode_batch(a)):
            assert w.dtype == g.dtype and w.tobytes() == g.tobytes()
    a = rng.uniform(0.0, 1.0, (5, enc.size))
    a[1, 0], a[3, 1] = 2.0, np.nan
    with pytest.raises(ValueError) as one:
        enc.decode(a[3])
    with pytest.raises(ValueError) as batch:
        enc.decode_batch(a)
    assert str(batch.value) == str(one.value)


# ---------------------------------------------------------------- single env


@pytest.mark.parametrize("obs, act", list(itertools.product(OBSERVATIONS, ACTIONS)))
def test_env_checker(obs, act):
    env = gym.make("cuelearn/Pool-v0", observation=obs, action=act, layout="random", render_mode="rgb_array",
                   render_width=128)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings count as failures
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_env_episode_and_info():
    env = gym.make("cuelearn/Pool-v0", max_shots=3)
    obs, info = env.reset(seed=1)
    assert obs.shape == (75,) and info == {"shot": 0, "reds_left": 15, "total": 0.0}
    total = 0.0
    for k in range(3):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        total += r
        assert info["shot"] == k + 1 and info["total"] == pytest.approx(total)
        assert set(info) >= {"first_hit", "potted", "white_potted", "cushion_hits", "hit_red", "action_clipped"}
    assert trunc and not term
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())


def test_env_terminates_when_reds_are_gone():
    lay = Layout("pool-7ft", {"white": (0.4, L / 2), "r1": (0.0296, L / 2)})
    env = PoolEnv(action="angle", layout=lay)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(np.array([0.05, 0.5], np.float32))
    assert r == 10.0 and term and not trunc and info["potted"] == ("r1",)


def test_env_seeding_reproducible():
    def rollout(seed):
        env = PoolEnv(layout="random")
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(5):
            out.append(env.step(env.action_space.sample())[0])
        return np.stack(out)

    np.testing.assert_array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3)[0], rollout(4)[0])


def test_env_layout_option_and_file(tmp_path):
    lay = Layout("pool-7ft", {"white": (0.3, 0.3), "r5": (0.6, 1.2)})
    p = tmp_path / "l.json"
    lay.save(p)
    env = PoolEnv(observation="positions", layout=str(p))
    obs, info = env.reset()
    assert info["reds_left"] == 1
    obs, _ = env.reset(options={"layout": "rack"})
    assert obs.reshape(16, 3)[:, 2].sum() == 0
    with pytest.raises(ValueError, match="overlap|off the cloth"):
        PoolEnv(layout=Layout("pool-7ft", {"white": (0.3, 0.3), "r1": (0.3, 0.31)}))


def test_render_rgb_array():
    env = gym.make("cuelearn/Pool-v0", render_mode="rgb_array", render_width=300)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 300, 3) and frame.dtype == np.uint8


# ---------------------------------------------------------------- vector env


def _step_both(native, reference, rng):
    """One step of both vector envs with the same random actions (some outside
    the box, clipped the same way by both); asserts equal transitions and
    returns the native env's."""
    a = rng.uniform(-0.1, 1.1, size=native.action_space.shape).astype(np.float32)
    r1 = native.step(a)
    r2 = reference.step(a)
    for x, y in zip(r1[:4], r2[:4]):
        np.testing.assert_array_equal(x, y)
    _assert_infos_equal(r1[4], r2[4])
    return r1


def _run_vector_equivalence(native, reference, steps, seed):
    rng = np.random.default_rng(seed)
    o1, i1 = native.reset(seed=seed)
    o2, i2 = reference.reset(seed=seed)
    np.testing.assert_array_equal(o1, o2)
    _assert_infos_equal(i1, i2)
    n_done = 0
    for _ in range(steps):
        r1 = _step_both(native, reference, rng)
        n_done += int(np.sum(r1[2] | r1[3]))
    return n_done


def _assert_infos_equal(a: dict, b: dict):
    assert list(a) == list(b)  # the same keys in the same order
    for k in a:
        assert a[k].dtype == b[k].dtype, k
        assert list(a[k]) == list(b[k]), k


@pytest.mark.parametrize("obs, layout", [("tuples", "random"), ("gray", "rack")])
def test_vector_env_equals_single_envs(obs, layout):
    """The native vector env gives exactly SyncVectorEnv's transitions over single envs, autoresets included."""
    kw = dict(observation=obs, layout=layout, max_shots=4)
    native = gym.make_vec("cuelearn/Pool-v0", num_envs=3, vectorization_mode="vector_entry_point", **kw)
    assert isinstance(native, PoolVectorEnv)
    assert native.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    reference = gym.make_vec("cuelearn/Pool-v0", num_envs=3, vectorization_mode="sync", **kw)
    assert reference.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    n_done = _run_vector_equivalence(native, reference, 14, seed=5)
    assert n_done >= 3  # episodes ended and were autoreset
    native.close()
    reference.close()


def test_vector_env_equals_single_envs_on_every_path_of_the_rules():
    """A longer run on more tables, checked against single envs step by step,
    that goes through every case of the rules' batch kernel and of their
    general placement: the white potted and put back on its starting place,
    the white potted with its starting place taken, a ball left in a pocket
    mouth, reds potted, games ending and autoresets."""
    from cuelearn.game import WHITE

    kw = dict(layout="random", max_shots=25)
    N = 8
    native = gym.make_vec("cuelearn/Pool-v0", num_envs=N, vectorization_mode="vector_entry_point", **kw)
    reference = gym.make_vec("cuelearn/Pool-v0", num_envs=N, vectorization_mode="sync", **kw)
    rng = np.random.default_rng(0)
    o1, i1 = native.reset(seed=0)
    o2, i2 = reference.reset(seed=0)
    np.testing.assert_array_equal(o1, o2)
    _assert_infos_equal(i1, i2)
    seen = dict.fromkeys(["respotted", "start_taken", "pocket_mouth", "red_potted", "autoreset"], 0)
    for _ in range(120):
        r1 = _step_both(native, reference, rng)
        seen["autoreset"] += N - int(r1[4].get("_first_hit", np.zeros(N, bool)).sum())
        for e in reference.envs:
            game = e.unwrapped.game
            o = game.last
            if o is None:  # reset on this step
                continue
            seen["respotted"] += o.moved.get(WHITE) == game.white_start
            seen["start_taken"] += o.white_potted and o.moved[WHITE] != game.white_start
            seen["pocket_mouth"] += any(k != WHITE for k in o.moved)
            seen["red_potted"] += bool(o.potted)
    assert min(seen.values()) > 0, seen
    # the games the native env hands out are its tables
    for i, g in enumerate(native.unwrapped.games):
        ref_game = reference.envs[i].unwrapped.game
        for name in ("pos", "vel", "spin", "motion", "pocket"):
            np.testing.assert_array_equal(getattr(g.state, name), getattr(ref_game.state, name))
        assert (g.shots, g.total, g.game_over, g.white_start) == \
            (ref_game.shots, ref_game.total, ref_game.game_over, ref_game.white_start)
    native.close()
    reference.close()


def test_vector_env_takes_back_changed_games():
    """A game changed between steps is what the next step plays on."""
    lay = Layout("pool-7ft", {"white": (0.4, L / 2), "r1": (0.0296, L / 2), "r2": (0.6, 1.5)})
    vec = PoolVectorEnv(2, action="angle")
    vec.reset(seed=0)
    vec.step(np.full((2, 2), 0.3, np.float32))
    vec.games[1].reset(layout=lay)
    vec.games[1].total = 5.0
    obs, r, term, trunc, info = vec.step(np.array([[0.2, 0.1], [0.05, 0.5]], np.float32))
    game = PoolGame(layout=lay)
    o = game.play(*vec.act_encoding.decode(np.array([0.05, 0.5], np.float32))[:2])
    assert r[1] == o.reward == 10.0 and info["potted"][1] == ("r1",) and info["total"][1] == 15.0
    np.testing.assert_array_equal(obs[1], vec.obs_encoding.encode(game.state))
    assert vec.games[1].shots == 1 and vec.games[0].shots == 2


def test_vector_env_state_round_trip_continues_exactly():
    """set_state(get_state()) on a fresh env: the same future, step for step
    (autoresets, layout draws and the tables' own generators included)."""
    def play(vec, steps, seed):
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(steps):
            o, r, te, tr, info = vec.step(rng.random((4, 3)).astype(np.float32))
            out.append((o, r, te, tr, info.get("potted"), info.get("first_hit")))
        return out

    a = PoolVectorEnv(4, layout="random", max_shots=3)
    a.reset(seed=7)
    play(a, 4, 0)
    arrays, info = a.get_state()
    json.dumps(info)  # the non-array part is JSON
    b = PoolVectorEnv(4, layout="random", max_shots=3)
    b.reset(seed=99)
    b.set_state(arrays, info)
    np.testing.assert_array_equal(a.observations(), b.observations())
    for (x, y) in zip(play(a, 6, 1), play(b, 6, 1)):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)
    assert [bb.reds.tolist() for bb in a.balls()] == [bb.reds.tolist() for bb in b.balls()]
    with pytest.raises(ValueError, match="4 tables but the env has 2"):
        PoolVectorEnv(2).set_state(arrays, info)


def test_vector_env_render_and_finished_game():
    vec = PoolVectorEnv(2, render_mode="rgb_array", render_width=128, layout="random")
    vec.reset(seed=4)
    vec.step(np.full((2, 3), 0.7, np.float32))
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (64, 128, 3) and frames[0].dtype == np.uint8
    view = TopView("pool-7ft", 128, antialias=True)
    for frame, g in zip(frames, vec.games):
        np.testing.assert_array_equal(frame, view.render_rgb(g.state))
    assert PoolVectorEnv(2).render() is None  # no render_mode
    # a game that is over and not being reset cannot be played on
    g = vec.games[1]
    g.resume(g.state, g.max_shots, g.total)
    with pytest.raises(RuntimeError, match=r"sub-env 1 .*call reset\(\) first"):
        vec.step(np.full((2, 3), 0.5, np.float32))


def test_vector_env_equals_independent_single_envs():
    """Sub-env i equals a PoolEnv reset with seed + i, stepping it by hand."""
    N, seed = 3, 20
    vec = PoolVectorEnv(N, layout="random", action="angle", max_shots=3)
    singles = [PoolEnv(layout="random", action="angle", max_shots=3) for _ in range(N)]
    ov, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=seed + i)
        np.testing.assert_array_equal(ov[i], o)
    rng = np.random.default_rng(0)
    done = np.zeros(N, bool)
    for _ in range(8):
        a = rng.uniform(0, 1, (N, 2)).astype(np.float32)
        ov, rv, tv, trv, _ = vec.step(a)
        for i, e in enumerate(singles):
            if done[i]:  # NEXT_STEP autoreset: this step is the reset
                o, _ = e.reset()
                r, t, tr = 0.0, False, False
            else:
                o, r, t, tr, _ = e.step(a[i])
            np.testing.assert_array_equal(ov[i], o)
            assert (rv[i], tv[i], trv[i]) == (r, t, tr)
        done = tv | trv


def test_vector_env_reset_mask_and_nan():
    vec = PoolVectorEnv(2)
    vec.reset(seed=0)
    vec.step(np.full((2, 3), 0.6, np.float32))
    obs, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert vec.games[0].shots == 0 and vec.games[1].shots == 1
    assert list(info["_shot"]) == [True, False]
    a = np.full((2, 3), 0.5, np.float32)
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        vec.step(a)


# ---------------------------------------------------------------- registration


def test_entry_point_names_register_envs():
    from importlib.metadata import entry_points

    from cuelearn.env.registration import register_envs

    eps = [ep for ep in entry_points(group="gymnasium.envs") if ep.name == "cuelearn"]
    assert eps and eps[0].load() is register_envs
    register_envs()  # idempotent
    spec = gym.spec("cuelearn/Pool-v0")
    assert spec.entry_point == "cuelearn.env.pool_env:PoolEnv"
    assert spec.vector_entry_point == "cuelearn.env.vector_env:PoolVectorEnv"


@pytest.mark.parametrize("env_id", ["cuelearn/Pool-v0", "cuelearn.env:cuelearn/Pool-v0"])
def test_make_in_a_fresh_interpreter(env_id):
    """No import of cuelearn first: the installed .pth hook registers the env
    when gymnasium is imported (only the tiny hook module is loaded before)."""
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'cuelearn.env' not in sys.modules and 'cuelearn.physics' not in sys.modules\n"
        f"env = gym.make({env_id!r}, observation='positions')\n"
        "obs, _ = env.reset(seed=0)\n"
        "vec = gym.make_vec('cuelearn/Pool-v0', num_envs=2, vectorization_mode='vector_entry_point')\n"
        "print(obs.shape, type(vec).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "(48,) PoolVectorEnv"
