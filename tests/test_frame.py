"""Two-player frames (cuelearn.game.frame): the visit rule, the end of a frame
and the scoring on constructed shots, one table and the batch form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.game import BALL_IDS, Frame, FrameBatch, Layout, PoolGame, breaker_of, frame_score, visit_continues
from cuelearn.physics import POCKETED, BallParams, get_table

R = BallParams().R
T7 = get_table("pool-7ft")
L, W = T7.length, T7.width

# Constructed shots (the geometry of tests/test_game.py), each with the points
# it must score, whether the visit goes on, and the reds it leaves.
POT = ({"white": (0.4, L / 2), "r1": (R + 0.001, L / 2), "r2": (0.5, 1.7)}, 0.05, math.pi)  # r1 into lc, white stays
POT_AND_WHITE = ({"white": (0.4, L / 2), "r1": (R + 0.001, L / 2), "r2": (0.5, 1.7)}, 0.3, math.pi)  # both into lc
MISS = ({"white": (0.3, 0.5), "r1": (0.7, 1.5)}, 0.1, -math.pi / 2)  # into the head cushion, nothing hit
WHITE_ONLY = ({"white": (0.3, 0.3), "r1": (0.7, 1.5)}, 0.3, math.radians(225))  # the white into lb
LAST_RED = ({"white": (0.4, L / 2), "r1": (R + 0.001, L / 2)}, 0.05, math.pi)  # the only red goes in


def frame_at(balls: dict, to_play: int = 0, shots: int = 0, points=(0.0, 0.0), max_shots: int = 300) -> Frame:
    f = Frame(layout=Layout("pool-7ft", balls), max_shots=max_shots)
    f.resume(f.game.layout.to_state(), to_play, shots, points)
    return f


def test_visit_rule_on_numbers_and_arrays():
    assert visit_continues(1, False) and visit_continues(3, False)
    assert not visit_continues(1, True) and not visit_continues(0, False) and not visit_continues(0, True)
    np.testing.assert_array_equal(visit_continues(np.array([0, 1, 2, 1]), np.array([False, False, True, False])),
                                  [False, True, False, True])
    assert frame_score(10.0, 9.5) == 1.0 and frame_score(-8.0, 0.0) == 0.0 and frame_score(12.5, 12.5) == 0.5
    np.testing.assert_array_equal(frame_score(np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0, 2.0])), [0, 0.5, 1])
    assert [breaker_of(k) for k in range(4)] == [0, 1, 0, 1]


@pytest.mark.parametrize("player", [0, 1])
def test_a_pot_continues_the_visit(player):
    balls, power, angle = POT
    f = frame_at(balls, to_play=player, points=(3.0, 4.0))
    shot = f.play(power, angle)
    assert shot.outcome.potted == {"r1": "lc"} and not shot.outcome.white_potted
    assert shot.player == player and shot.continues and f.to_play == player
    expect = [3.0, 4.0]
    expect[player] += 10.0
    assert f.points == expect and not f.over


def test_a_pot_with_the_white_ends_the_visit():
    balls, power, angle = POT_AND_WHITE
    f = frame_at(balls, to_play=0)
    shot = f.play(power, angle)
    assert shot.outcome.potted == {"r1": "lc"} and shot.outcome.white_potted
    assert not shot.continues and f.to_play == 1
    assert f.points == [2.0, 0.0]  # +10 for the red, -8 for the white
    assert tuple(f.game.state.pos[0]) == balls["white"]  # respotted as the game does
    assert f.game.reds_left == 1 and not f.over


def test_a_miss_ends_the_visit_and_a_potted_white_costs_eight():
    f = frame_at(MISS[0], to_play=1, points=(1.0, 2.0))
    shot = f.play(*MISS[1:])
    assert shot.outcome.first_hit is None and shot.outcome.reward == 0.0
    assert not shot.continues and f.to_play == 0 and f.points == [1.0, 2.0]
    f = frame_at(WHITE_ONLY[0], to_play=0)
    shot = f.play(*WHITE_ONLY[1:])
    assert shot.outcome.white_potted and not shot.continues and f.to_play == 1 and f.points == [-8.0, 0.0]


def test_a_red_hit_scores_half_and_ends_the_visit():
    f = Frame(breaker=1)
    shot = f.play(0.3, math.pi / 2)  # straight up into the rack
    assert shot.outcome.first_hit == "r1" and not shot.outcome.potted and shot.outcome.reward == 0.5
    assert shot.player == 1 and f.points == [0.0, 0.5] and f.to_play == 0 and not f.over


def test_the_last_red_ends_the_frame_and_decides_it():
    f = frame_at(LAST_RED[0], to_play=0, shots=40, points=(20.0, 25.0))
    shot = f.play(*LAST_RED[1:])
    assert shot.over and f.over and f.game.last.terminated and f.game.reds_left == 0
    assert f.points == [30.0, 25.0] and f.score == 1.0


def test_the_shot_limit_ends_the_frame_and_equal_totals_draw():
    f = frame_at(MISS[0], to_play=0, shots=299, points=(10.0, 10.0))
    shot = f.play(*MISS[1:])
    assert shot.over and f.game.last.truncated and not f.game.last.terminated and f.game.shots == 300
    assert f.points == [10.0, 10.0] and f.score == 0.5
    # one shot short of the limit the frame goes on
    f = frame_at(MISS[0], to_play=0, shots=298, points=(10.0, 10.0))
    assert not f.play(*MISS[1:]).over


def test_a_whole_frame_alternates_visits():
    """Every shot's points go to the player at the table and visits change
    exactly on shots that do not pot a red or pot the white."""
    rng = np.random.default_rng(3)
    f = Frame(breaker=1, max_shots=60)
    pts = [0.0, 0.0]
    while not f.over:
        who = f.to_play
        shot = f.play(rng.uniform(0.2, 1.0), rng.uniform(0, 2 * math.pi))
        pts[who] += shot.outcome.reward
        pot = bool(shot.outcome.potted) and not shot.outcome.white_potted
        assert shot.continues == pot and f.to_play == (who if pot else 1 - who)
    assert f.points == pts and f.game.shots <= 60


def test_batch_steps_like_one_table_each():
    """The batch form on the constructed positions (plus two racks) gives what
    one Frame per table gives, shot for shot."""
    cases = [(POT, 0, 0, (3.0, 4.0)), (POT_AND_WHITE, 1, 5, (0.0, 0.0)), (MISS, 1, 299, (10.0, 10.0)),
             (WHITE_ONLY, 0, 0, (0.0, 0.0)), (LAST_RED, 0, 40, (20.0, 25.0))]
    batch = FrameBatch(len(cases) + 2)
    frames = []
    for i, ((balls, _, _), who, shots, pts) in enumerate(cases):
        f = frame_at(balls, who, shots, pts)
        frames.append(f)
        batch.set_table(i, f.game.state, who, shots, pts, white_start=balls["white"])
    batch.start([5, 6], [0, 1])
    frames += [Frame(breaker=0), Frame(breaker=1)]
    power = np.array([c[0][1] for c in cases] + [0.8, 0.3])
    angle = np.array([c[0][2] for c in cases] + [math.pi / 2, math.pi / 2])
    rows = np.arange(len(frames))
    for _ in range(3):
        live = rows[~batch.over]
        st = batch.step(live, power[live], angle[live])
        for k, i in enumerate(live.tolist()):
            shot = frames[i].play(power[i], angle[i])
            assert st.player[k] == shot.player and st.reward[k] == shot.outcome.reward
            assert st.continues[k] == shot.continues and st.over[k] == shot.over
            np.testing.assert_array_equal(batch.pos[i], frames[i].game.state.pos)
            np.testing.assert_array_equal(batch.motion[i], frames[i].game.state.motion)
            assert list(batch.points[i]) == frames[i].points and batch.to_play[i] == frames[i].to_play
            assert batch.shots[i] == frames[i].game.shots
    assert list(batch.over[:5]) == [False, False, True, False, True]
    assert batch.terminated[4] and not batch.terminated[2]
    np.testing.assert_array_equal(batch.score([2, 4]), [0.5, 1.0])


def test_batch_keeps_visits_and_best_visit():
    balls, power, angle = POT
    batch = FrameBatch(1, layout=Layout("pool-7ft", balls))
    batch.start([0], 1)
    assert list(batch.visits[0]) == [0, 1] and batch.to_play[0] == 1
    batch.step([0], [power], [angle])  # B pots: the visit goes on
    assert list(batch.visits[0]) == [0, 1] and batch.visit_points[0] == 10.0
    batch.step([0], [0.1], [-math.pi / 2])  # B plays into the head cushion and misses: A's visit
    assert list(batch.visits[0]) == [1, 1] and batch.to_play[0] == 0 and list(batch.best_visit[0]) == [0.0, 10.0]
    assert batch.visit_points[0] == 0.0  # A's visit starts from nothing


def test_rack_and_breaker():
    batch = FrameBatch(2)
    batch.start([0, 1], [0, 1])
    np.testing.assert_array_equal(batch.pos[0], PoolGame().state.pos)
    assert list(batch.to_play) == [0, 1] and not batch.over.any() and list(batch.reds_left) == [15, 15]
    assert np.all(batch.motion[:, 1:] != POCKETED) and len(BALL_IDS) == batch.pos.shape[1]


def test_bad_arguments():
    with pytest.raises(ValueError, match="breaker"):
        Frame(breaker=2)
    with pytest.raises(ValueError, match="not 'random'"):
        FrameBatch(2, layout="random")
    with pytest.raises(ValueError, match="at least 1 table"):
        FrameBatch(0)
    batch = FrameBatch(2)
    with pytest.raises(ValueError, match="no frame in progress"):
        batch.step([0], [0.5], [0.0])
    batch.start([0], 0)
    with pytest.raises(ValueError, match="power"):
        batch.step([0], [1.5], [0.0])
