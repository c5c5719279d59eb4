"""Tests for cuelearn.game: layouts, the paper's scoring on constructed shots, respots."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cuelearn.game import (BALL_IDS, RED_IDS, GameOver, Layout, LayoutError, PoolGame, load_layout, parse_layout,
                           rack_layout, random_layout, score_turn, settle)
from cuelearn.game.layout import CUSHION_MARGIN, RACK_GAP, nearest_free_spot
from cuelearn.physics import POCKETED, BallParams, BallState, get_table, validate_state

R = BallParams().R
T7 = get_table("pool-7ft")
L, W = T7.length, T7.width


def play(balls: dict, power: float, angle: float, **kw):
    game = PoolGame(layout=Layout("pool-7ft", balls))
    return game, game.play(power, angle, **kw)


# ---------------------------------------------------------------- layouts


def test_ball_ids():
    assert BALL_IDS == ("white",) + tuple(f"r{i}" for i in range(1, 16))


@pytest.mark.parametrize("table", ["pool-7ft", "pool-9ft", "snooker-12ft"])
def test_rack_geometry(table):
    t = get_table(table)
    lay = rack_layout(table)
    assert lay.white == (t.width / 2, t.length / 4)
    assert lay.balls["r1"] == pytest.approx((t.width / 2, 3 * t.length / 4), abs=1e-15)
    xy = np.array([lay.balls[r] for r in RED_IDS])
    d = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    # tight triangle: every ball's nearest neighbour is 2R + gap away, no closer
    assert d.min() == pytest.approx(2 * R + RACK_GAP, abs=1e-12)
    assert np.all(xy[:, 1] >= 3 * t.length / 4 - 1e-12)  # rows run toward the foot cushion
    validate_state(t, lay.to_state())


def test_random_layout_seeded_valid_and_uniform():
    a, b, c = random_layout(7), random_layout(7), random_layout(8)
    assert a == b and a != c
    assert len(a.balls) == 16
    gen = np.random.default_rng(7)
    assert random_layout(gen) == a  # a Generator is used as is
    xs = []
    for seed in range(60):
        lay = random_layout(seed)
        validate_state(T7, lay.to_state())
        xy = np.array(list(lay.balls.values()))
        assert np.all(xy[:, 0] >= R + CUSHION_MARGIN - 1e-12) and np.all(xy[:, 0] <= W - R - CUSHION_MARGIN + 1e-12)
        assert np.all(xy[:, 1] >= R + CUSHION_MARGIN - 1e-12) and np.all(xy[:, 1] <= L - R - CUSHION_MARGIN + 1e-12)
        for cx, cy, r, _ in T7.pockets:
            assert np.all(np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) > r)
        xs.append(xy)
    xs = np.concatenate(xs)
    # uniform: each half of the table (in y) holds about half the balls
    frac = np.mean(xs[:, 1] < L / 2)
    assert 0.4 < frac < 0.6


def test_random_layout_fewer_reds():
    lay = random_layout(1, n_reds=3)
    assert lay.reds == ("r1", "r2", "r3")
    st = lay.to_state()
    assert np.all(st.motion[4:] == POCKETED) and np.all(st.pocket[4:] == -1)


def test_layout_file_roundtrip(tmp_path):
    lay = random_layout(3, "pool-9ft")
    p = tmp_path / "lay.json"
    lay.save(p)
    assert load_layout(p) == lay
    obj = json.loads(p.read_text())
    assert obj["table"] == "pool-9ft" and set(obj["balls"]) == set(BALL_IDS)


@pytest.mark.parametrize("obj, words", [
    ([1, 2], "JSON object"),
    ({"balls": {}}, "balls"),
    ({"table": "pool-8ft", "balls": {"white": {"x": 0.5, "y": 0.5}}}, "unknown table"),
    ({"balls": {"white": {"x": 0.5, "y": 0.5}, "r16": {"x": 0.5, "y": 1.5}}}, "unknown ball id 'r16'"),
    ({"balls": {"white": {"x": 0.5, "y": 0.5}, "red": {"x": 0.5, "y": 1.5}}}, "unknown ball id 'red'"),
    ({"balls": {"r1": {"x": 0.5, "y": 1.5}}}, "no white"),
    ({"balls": {"white": {"x": 0.5, "y": 0.5}}}, "no red"),
    ({"balls": {"white": {"x": 0.5}, "r1": {"x": 0.5, "y": 1.5}}}, "x and y"),
    ({"balls": {"white": {"x": "a", "y": 0.5}, "r1": {"x": 0.5, "y": 1.5}}}, "must be a number"),
    ({"balls": {"white": {"x": 0.5, "y": 0.5, "z": 1}, "r1": {"x": 0.5, "y": 1.5}}}, "unknown field 'z'"),
    ({"balls": {"white": {"x": 0.01, "y": 0.5}, "r1": {"x": 0.5, "y": 1.5}}}, "off the cloth"),
    ({"balls": {"white": {"x": 0.5, "y": 2.5}, "r1": {"x": 0.5, "y": 1.5}}}, "off the cloth"),
    ({"balls": {"white": {"x": 0.5, "y": 0.5}, "r1": {"x": 0.52, "y": 0.51}}}, "overlap"),
    ({"tabel": "pool-7ft", "balls": {"white": {"x": 0.5, "y": 0.5}}}, "unknown key"),
])
def test_layout_errors(obj, words):
    with pytest.raises(LayoutError, match=words) as info:
        parse_layout(obj)
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_layout_file_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(LayoutError, match="not valid JSON"):
        load_layout(bad)
    with pytest.raises(LayoutError, match="cannot read"):
        load_layout(tmp_path / "missing.json")


def test_left_out_red_is_off_the_table():
    game = PoolGame(layout=Layout("pool-7ft", {"white": (0.5, 0.5), "r3": (0.5, 1.5)}))
    assert game.reds_left == 1
    assert game.state.motion[BALL_IDS.index("r1")] == POCKETED


# ---------------------------------------------------------------- scoring


def test_score_turn_table():
    assert score_turn(0, False, False) == 0.0
    assert score_turn(0, False, True) == 0.5
    assert score_turn(1, False, True) == 10.0
    assert score_turn(2, False, True) == 20.0
    assert score_turn(0, True, False) == -8.0
    assert score_turn(0, True, True) == -8.0  # red hit, white in: no +0.5
    assert score_turn(1, True, True) == 2.0


def test_red_on_the_lip_potted_straight():
    # red on the lip of the left side pocket, white straight behind it
    game, o = play({"white": (0.4, L / 2), "r1": (R + 0.001, L / 2)}, 0.05, math.pi)
    assert o.potted == {"r1": "lc"} and not o.white_potted and o.first_hit == "r1"
    assert o.reward == 10.0
    assert o.terminated and o.game_over and game.reds_left == 0
    with pytest.raises(GameOver):
        game.play(0.5, 0.0)


def test_white_into_a_pocket_is_respotted():
    start = (0.3, 0.3)
    game, o = play({"white": start, "r1": (0.7, 1.5)}, 0.3, math.radians(225))
    assert o.white_potted and o.white_pocket == "lb" and o.first_hit is None and not o.potted
    assert o.reward == -8.0
    assert o.result.state.motion[0] == POCKETED  # the physics put it in the pocket...
    assert game.state.motion[0] != POCKETED  # ...the rules put it back
    assert tuple(game.state.pos[0]) == start and o.moved == {"white": start}
    assert game.total == -8.0 and not o.game_over


def test_miss_everything_scores_zero():
    game, o = play({"white": (0.3, 0.5), "r1": (0.7, 1.5)}, 0.1, -math.pi / 2)
    assert o.first_hit is None and not o.potted and not o.white_potted
    assert o.cushion_hits >= 1
    assert o.reward == 0.0


def test_red_hit_not_potted():
    game = PoolGame()
    o = game.play(0.3, math.pi / 2)
    assert o.first_hit == "r1" and o.hit_red and not o.potted and not o.white_potted
    assert o.reward == 0.5
    assert game.shots == 1 and game.total == 0.5


def test_red_and_white_potted_together():
    start = (0.4, L / 2)
    game, o = play({"white": start, "r1": (R + 0.001, L / 2), "r2": (0.5, 1.7)}, 0.3, math.pi)
    assert o.potted == {"r1": "lc"} and o.white_potted and o.white_pocket == "lc"
    assert o.reward == 2.0
    assert tuple(game.state.pos[0]) == start
    assert game.state.motion[BALL_IDS.index("r1")] == POCKETED  # the red stays off
    assert game.reds_left == 1


def test_strike_mapping():
    game = PoolGame(max_speed=5.0)
    s = game.strike_for(0.5, math.pi / 2)
    assert s.ball == "white" and s.V0 == 2.5 and s.phi == pytest.approx(90.0) and s.theta == 0 and s.a == 0
    assert game.strike_for(1.0, -math.pi / 2).phi == pytest.approx(270.0)
    for bad in (-0.1, 1.1, float("nan")):
        with pytest.raises(ValueError, match="power"):
            game.strike_for(bad, 0.0)
    with pytest.raises(ValueError, match="angle"):
        game.strike_for(0.5, float("inf"))
    with pytest.raises(ValueError):
        game.strike_for(0.5, 0.0, a=0.9, b=0.9)


def test_shot_limit():
    game = PoolGame(max_shots=2)
    game.play(0.0, 0.0)
    o = game.play(0.0, 0.0)
    assert o.truncated and not o.terminated and o.game_over
    game.reset()
    assert game.shots == 0 and not game.game_over and game.total == 0.0


def test_apply_matches_play():
    """apply() on a result simulated elsewhere gives the same outcome as play()."""
    from cuelearn.physics import simulate

    a, b = PoolGame(layout="random", seed=5), PoolGame(layout="random", seed=5)
    for power, angle in [(0.7, 1.0), (0.4, 3.0), (0.9, 5.0)]:
        oa = a.play(power, angle)
        s = b.strike_for(power, angle)
        ob = b.apply(s, simulate(b.table, b.state, s, record=False))
        assert oa.reward == ob.reward and oa.potted == ob.potted and oa.first_hit == ob.first_hit
        np.testing.assert_array_equal(a.state.pos, b.state.pos)


# ---------------------------------------------------------------- settling


def _state(balls: dict, potted=()) -> BallState:
    pos = np.zeros((16, 2))
    motion = np.full(16, POCKETED)
    for k, bid in enumerate(BALL_IDS):
        if bid in balls:
            pos[k] = balls[bid]
            motion[k] = 0 if bid not in potted else POCKETED
    pocket = np.where(np.isin(np.array(BALL_IDS), list(potted)), 0, -1)
    return BallState(BALL_IDS, pos, np.zeros((16, 2)), np.zeros((16, 3)), motion, pocket)


def test_respot_when_start_is_taken():
    start = (0.5, 0.5)
    st = _state({"white": (-0.03, -0.03), "r1": start, "r2": (0.5, 1.5)}, potted=("white",))
    new, moved = settle(T7, st, start, R)
    w = np.array(moved["white"])
    d = np.hypot(*(w - start))
    assert 2 * R <= d <= 2 * R + R / 4 + 1e-9  # the nearest free spot, to within the search step
    validate_state(T7, new)


def test_ball_in_a_pocket_mouth_is_put_on_the_cloth():
    # a red resting between the jaws of the left side pocket, outside the cloth rectangle
    st = _state({"white": (0.5, 0.5), "r1": (-0.01, L / 2), "r2": (0.5, 1.5)})
    with pytest.raises(ValueError):
        validate_state(T7, st)
    new, moved = settle(T7, st, (0.5, 0.5), R)
    assert set(moved) == {"r1"}
    assert moved["r1"] == pytest.approx((R + CUSHION_MARGIN, L / 2))
    validate_state(T7, new)


def test_nearest_free_spot_clamps_and_avoids():
    x, y = nearest_free_spot(T7, (-1.0, 5.0), np.zeros((0, 2)), R)
    assert (x, y) == pytest.approx((R + CUSHION_MARGIN, L - R - CUSHION_MARGIN))


def test_random_play_keeps_states_valid():
    """Many random shots: every state the game hands on is valid for the physics."""
    game = PoolGame(layout="random", seed=11)
    rng = np.random.default_rng(0)
    moved = 0
    for _ in range(400):
        if game.game_over:
            game.reset()
        o = game.play(rng.uniform(), rng.uniform(0, 2 * math.pi))
        moved += bool(o.moved)
        validate_state(game.table, game.state)
        assert np.all(game.state.vel == 0) and np.all(game.state.motion[game.state.motion != POCKETED] == 0)
        assert game.state.motion[0] != POCKETED
    assert moved > 0
