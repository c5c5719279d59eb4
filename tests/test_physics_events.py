"""Event detection edge cases: the root finder must never miss or invent a contact."""

import numpy as np
import pytest

from cuelearn.physics import BallParams, BallState, Models, POCKETED, Strike, get_table, simulate, simulate_batch
from cuelearn.physics.engine import EV_BALL_BALL, EV_JAW
from cuelearn.physics.roots import first_descending_root

R = BallParams().R
TABLE = get_table("pool-7ft")
ELASTIC = Models(ball_ball="frictionless-elastic")


def _ball_ball_events(res):
    return int(np.sum(res.events.kind == EV_BALL_BALL))


def test_first_descending_root_of_known_polynomials():
    # (t - 1)(t - 2)(t - 3)(t - 4) is positive on (0, 1): first descending root at 1
    c = np.poly([1.0, 2.0, 3.0, 4.0])
    assert first_descending_root(*c, 10.0) == pytest.approx(1.0, abs=1e-14)
    # only the roots inside the interval count
    assert first_descending_root(*c, 0.5) == np.inf
    # a double root is a touch, not a crossing: (t - 1)^2 + 1e-3 never reaches zero
    assert first_descending_root(0.0, 0.0, 1.0, -2.0, 1.0 + 1e-3, 10.0) == np.inf
    # a very shallow dip below zero is still found
    t = first_descending_root(0.0, 0.0, 1.0, -2.0, 1.0 - 1e-12, 10.0)
    assert t == pytest.approx(1.0 - 1e-6, abs=1e-9)
    # starting in contact is the caller's business
    assert first_descending_root(0.0, 0.0, 1.0, -1.0, 0.0, 10.0) == np.inf


@pytest.mark.parametrize("miss", [-1e-7, 1e-7])
def test_grazing_contacts_are_found_and_near_misses_are_not(miss):
    # the cue ball's path passes the object ball at a lateral distance of 2R + miss
    state = BallState.from_arrays(["cue", "1"], [[0.3, 0.4], [0.3 + 2 * R + miss, 0.8]], vel=[[0.0, 1.0], [0, 0]])
    res = simulate(TABLE, state, models=ELASTIC)
    hits = _ball_ball_events(res)
    assert hits == (1 if miss < 0 else 0)


def test_balls_starting_in_contact_and_approaching_collide_at_once():
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 0.5 + 2 * R]], vel=[[0.0, 1.0], [0, 0]])
    res = simulate(TABLE, state, models=ELASTIC)
    ev = res.events
    k = int(np.flatnonzero(ev.kind == EV_BALL_BALL)[0])
    assert ev.time[k] < 1e-12  # at once (up to rounding of the initial separation)
    assert ev.post_state[k, 1, 3] == pytest.approx(1.0, rel=1e-12)


def test_balls_in_contact_and_separating_do_not_collide():
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 0.5 + 2 * R]], vel=[[0.0, -1.0], [0, 0]])
    res = simulate(TABLE, state, models=ELASTIC)
    ev = res.events
    first = ev.time[ev.kind == EV_BALL_BALL]
    assert first.size == 0 or first[0] > 1.0  # only after coming back off the cushion
    assert ev.kind[0] != EV_BALL_BALL


def test_two_balls_moving_together_do_not_generate_collisions():
    # touching, same velocity along their line of centres
    state = BallState.from_arrays(["a", "b"], [[0.5, 0.5], [0.5, 0.5 + 2 * R + 1e-9]], vel=[[0.0, 1.0], [0.0, 1.0]])
    res = simulate(TABLE, state)
    assert not res.truncated
    assert _ball_ball_events(res) < 50


def test_a_break_from_a_touching_rack_resolves_without_overlap_or_truncation():
    w, l = TABLE.width, TABLE.length
    d = 2 * R + 2e-6
    xy = [[w / 2, l / 4]]
    for row in range(5):
        for k in range(row + 1):
            xy.append([w / 2 + (k - row / 2) * d, 3 * l / 4 + row * d * np.sqrt(3) / 2])
    ids = ["cue"] + [str(i) for i in range(1, 16)]
    res = simulate(TABLE, BallState.at_rest(ids, xy), Strike("cue", V0=6.0, phi=90.0))
    assert not res.truncated
    assert res.first_hit_id == "1"
    on = res.state.motion != POCKETED
    p = res.state.pos[on]
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p)) * 1.0
    assert dist.min() >= 2 * R
    assert _ball_ball_events(res) > 15


def test_a_ball_resting_on_a_jaw_stays_put_and_is_hit_when_pushed_into_it():
    jaw = TABLE.circular[TABLE.circular_ids.index("4t")]  # a side-pocket jaw on the x = 0 rail
    # rest the ball against the jaw, in the pocket mouth (past the straight rail's end)
    direction = np.array([0.8, 0.6])
    centre = jaw[:2] + (R + jaw[2]) * direction
    rest = simulate(TABLE, BallState.at_rest(["a"], [centre]), validate=False)
    assert rest.n_events == 0
    pushed = simulate(TABLE, BallState.from_arrays(["a"], [centre], vel=[-direction * 0.5]), validate=False)
    ev = pushed.events
    assert ev.kind[0] == EV_JAW and ev.time[0] < 1e-12
    assert np.dot(ev.post_state[0, 0, 2:4], direction) > 0  # bounced off


def test_max_events_truncates_instead_of_looping():
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 1.0]], vel=[[0.3, 2.0], [0, 0]])
    res = simulate(TABLE, state, max_events=3)
    assert res.truncated and res.n_events == 3
    res = simulate(TABLE, state, t_max=0.05)
    assert res.truncated and res.duration == pytest.approx(0.05)


def test_batch_is_bit_identical_to_single_shots():
    rng = np.random.default_rng(3)
    B = 12
    ids = ["cue", "1", "2", "3"]
    pos = np.empty((B, 4, 2))
    for b in range(B):
        while True:
            p = np.column_stack([rng.uniform(0.1, TABLE.width - 0.1, 4), rng.uniform(0.1, TABLE.length - 0.1, 4)])
            d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(4)
            if d.min() > 2 * R + 1e-3:
                break
        pos[b] = p
    states = BallState(ids, pos, np.zeros((B, 4, 2)), np.zeros((B, 4, 3)), np.zeros((B, 4), dtype=np.int64))
    strikes = np.column_stack([rng.uniform(0.5, 6, B), rng.uniform(0, 360, B), np.zeros(B),
                               rng.uniform(-0.4, 0.4, B), rng.uniform(-0.4, 0.4, B)])
    batch = simulate_batch(TABLE, states, strikes, 0)
    for b in range(B):
        single = simulate(TABLE, BallState.at_rest(ids, pos[b]), Strike(0, *strikes[b]), record=False)
        got = batch.result(b)
        assert np.array_equal(got.state.pos, single.state.pos)
        assert np.array_equal(got.state.vel, single.state.vel)
        assert np.array_equal(got.state.pocket, single.state.pocket)
        assert got.n_events == single.n_events and got.duration == single.duration
        assert got.first_hit == single.first_hit and got.cushion_hits == single.cushion_hits


def test_recording_the_log_does_not_change_the_physics():
    state = BallState.at_rest(["cue", "1"], [[0.4, 0.4], [0.45, 1.2]])
    s = Strike("cue", V0=3.0, phi=85.0, a=0.2, b=-0.3)
    a = simulate(TABLE, state, s, record=True)
    b = simulate(TABLE, state, s, record=False)
    assert np.array_equal(a.state.pos, b.state.pos) and a.n_events == b.n_events
    # the log's replay ends where the simulation did
    end = a.events.state_at(a.duration + 1.0)
    assert np.allclose(end.pos, a.state.pos, atol=1e-9)


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="off the cloth"):
        simulate(TABLE, BallState.at_rest(["a"], [[5.0, 1.0]]))
    with pytest.raises(ValueError, match="overlap"):
        simulate(TABLE, BallState.at_rest(["a", "b"], [[0.5, 1.0], [0.51, 1.0]]))
    with pytest.raises(ValueError, match="finite"):
        Strike("a", V0=float("nan"), phi=0.0)
    with pytest.raises(ValueError, match="unknown ball-ball model"):
        Models(ball_ball="nope")
    with pytest.raises(ValueError, match="NaN"):
        simulate(TABLE, BallState.from_arrays(["a"], [[0.5, 1.0]], vel=[[np.nan, 0.0]]))


@pytest.mark.parametrize("name", ["pool-7ft", "pool-9ft", "snooker-12ft"])
def test_every_table_preset_plays_shots_to_rest(name):
    table = get_table(name)
    rng = np.random.default_rng(11)
    for _ in range(30):
        xy = np.column_stack([rng.uniform(0.1, table.width - 0.1, 3), rng.uniform(0.1, table.length - 0.1, 3)])
        if np.min(np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(3)) < 2 * R + 1e-3:
            continue
        res = simulate(table, BallState.at_rest(["a", "b", "c"], xy), Strike("a", rng.uniform(1, 6), rng.uniform(0, 360)))
        assert not res.truncated
        on = res.state.motion != POCKETED
        p = res.state.pos[on]
        near_pocket = np.min(np.linalg.norm(p[:, None] - table.pockets[None, :, :2], axis=-1), axis=1) < 0.15
        inside = (p[:, 0] > 0) & (p[:, 0] < table.width) & (p[:, 1] > 0) & (p[:, 1] < table.length)
        assert np.all(inside | near_pocket)
