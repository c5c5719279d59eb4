"""Invariants of the simulator on random layouts and shots (hypothesis)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cuelearn.physics import BallParams, BallState, Models, POCKETED, Strike, get_table, simulate
from cuelearn.physics.motion import kinetic_energy
from cuelearn.physics.params import pack_params, CueParams

P = BallParams()
R = P.R
TABLE = get_table("pool-7ft")
PACKED = pack_params(P, TABLE.cushion_height, CueParams())


@st.composite
def layouts(draw, max_balls=6):
    n = draw(st.integers(2, max_balls))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    pos = []
    while len(pos) < n:
        p = np.array([rng.uniform(R + 1e-3, TABLE.width - R - 1e-3), rng.uniform(R + 1e-3, TABLE.length - R - 1e-3)])
        if all(np.linalg.norm(p - q) > 2 * R + 1e-4 for q in pos):
            pos.append(p)
    return np.array(pos)


shots = st.tuples(
    st.floats(0.05, 7.0), st.floats(0.0, 360.0), st.floats(0.0, 30.0), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6)
)
models = st.sampled_from(["frictionless-elastic", "frictional-inelastic"])


def _event_states(res):
    ev = res.events
    return [ev.state_at(t) for t in np.unique(ev.time)]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layouts(), shots, models)
def test_invariants_hold_on_random_shots(pos, shot, bb):
    ids = [f"b{i}" for i in range(len(pos))]
    state = BallState.at_rest(ids, pos)
    strike = Strike(0, *shot)
    res = simulate(TABLE, state, strike, models=Models(ball_ball=bb))
    assert not res.truncated

    # the ball count is conserved and pocketed balls sit at their pocket
    assert res.state.n == len(pos)
    for k in range(res.state.n):
        if res.state.motion[k] == POCKETED:
            p = TABLE.pockets[res.state.pocket[k]]
            assert np.allclose(res.state.pos[k], p[:2])
        else:
            assert res.state.pocket[k] == -1

    energies = []
    for s in _event_states(res):
        on = s.motion != POCKETED
        p = s.pos[on]
        # no overlap at any event
        if len(p) > 1:
            d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p))
            assert d.min() > 2 * R - 1e-9
        # balls stay on the cloth (or in a pocket mouth, inside the cushions) unless pocketed
        near_pocket = np.min(np.linalg.norm(p[:, None] - TABLE.pockets[None, :, :2], axis=-1), axis=1) < 0.15
        inside = (p[:, 0] >= R - 1e-6) & (p[:, 0] <= TABLE.width - R + 1e-6) & \
                 (p[:, 1] >= R - 1e-6) & (p[:, 1] <= TABLE.length - R + 1e-6)
        assert np.all(inside | near_pocket)
        energies.append(kinetic_energy(s.vel, s.spin, s.motion, PACKED))
    # energy never grows (the strike happens before the first event)
    e0 = kinetic_energy(res.events.initial.vel, res.events.initial.spin, res.events.initial.motion, PACKED)
    energies = [e0] + energies
    for a, b in zip(energies, energies[1:]):
        assert b <= a * (1 + 1e-9) + 1e-12

    # same input, same output
    again = simulate(TABLE, state, strike, models=Models(ball_ball=bb), record=False)
    assert np.array_equal(again.state.pos, res.state.pos) and again.n_events == res.n_events


@settings(max_examples=30, deadline=None)
@given(layouts(max_balls=4), st.lists(st.floats(-3, 3), min_size=2, max_size=2), st.lists(st.floats(-60, 60), min_size=3, max_size=3))
def test_invariants_hold_with_initial_velocities_and_spin(pos, v, w):
    vel = np.zeros((len(pos), 2))
    spin = np.zeros((len(pos), 3))
    vel[0] = v
    spin[0] = w
    res = simulate(TABLE, BallState.from_arrays([str(i) for i in range(len(pos))], pos, vel, spin))
    assert not res.truncated
    final = res.state
    on = final.motion != POCKETED
    assert np.all(final.vel[on] == 0) and np.all(final.spin[on] == 0)  # everything comes to rest
