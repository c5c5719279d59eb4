"""Model registries, their dispatch, and the strike's throttles."""

import math

import numpy as np
import pytest
from numba import njit

from cuelearn.physics import REGISTRIES, BallParams, BallState, CueParams, Models, Strike, get_table, simulate
from cuelearn.physics.resolve.registry import Registry
from cuelearn.physics.resolve.strike.instantaneous_point import squirt_angle, strike_velocity

P = BallParams()
CUE = CueParams()
TABLE = get_table("pool-7ft")


@njit
def _add(x, y):
    x[0] += y


@njit
def _mul(x, y):
    x[0] *= y


@njit
def _sub(x, y):
    x[0] -= y


def test_a_registry_dispatches_each_code_to_its_own_model():
    reg = Registry("toy", "(x, y)", {"add": _add, "mul": _mul, "sub": _sub}, default="add")
    assert reg.codes == {"add": 0, "mul": 1, "sub": 2}
    d = reg.dispatch

    @njit
    def run(code):
        x = np.ones(1)
        d(code, x, 3.0)
        return x[0]

    assert [run(reg.code(name)) for name in ("add", "mul", "sub")] == [4.0, 3.0, -2.0]
    with pytest.raises(ValueError, match="unknown toy model 'div'; known: add, mul, sub"):
        reg.code("div")


def test_every_event_kind_has_a_registry_with_its_default_registered():
    assert set(REGISTRIES) == {"ball_ball", "cushion", "transition", "pocket", "strike"}
    for reg in REGISTRIES.values():
        assert reg.default in reg.codes
    assert Models().codes.tolist() == [REGISTRIES[k].code(REGISTRIES[k].default)
                                       for k in ("ball_ball", "cushion", "transition", "pocket", "strike")]


@pytest.mark.parametrize("kind", ["ball_ball", "cushion", "transition", "pocket", "strike"])
def test_an_unknown_model_name_is_refused_for_every_kind(kind):
    with pytest.raises(ValueError, match="unknown .* model 'magic'"):
        Models(**{kind: "magic"})


def test_the_ball_ball_model_chosen_is_the_one_run():
    # a head-on hit: elastic exchanges the velocity, inelastic keeps (1 - e)/2 of it
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 0.5 + 2 * P.R + 1e-3]], vel=[[0.0, 1.5], [0, 0]])
    after = {}
    for name in REGISTRIES["ball_ball"].codes:
        ev = simulate(TABLE, state, models=Models(ball_ball=name)).events
        k = int(np.flatnonzero(ev.kind == 2)[0])
        after[name] = ev.post_state[k, 0, 3] / ev.state_at(ev.time[k] - 1e-12).vel[0, 1]
    assert after["frictionless-elastic"] == pytest.approx(0.0, abs=1e-9)
    assert after["frictional-inelastic"] == pytest.approx((1 - P.e_b) / 2, rel=1e-9)


def _initial(cue, a=0.3, b=-0.4, theta=5.0, phi=30.0):
    res = simulate(TABLE, BallState.at_rest(["cue"], [[0.5, 0.5]]), Strike("cue", V0=2.0, phi=phi, theta=theta, a=a, b=b),
                   cue=cue, max_events=1)
    return res.events.initial.vel[0].copy(), res.events.initial.spin[0].copy()


def test_default_throttles_are_the_model_as_derived():
    v, w = _initial(CUE)
    ref = strike_velocity(P.m, CUE.M, P.R, CUE.end_mass, 2.0, 30.0, 5.0, 0.3, -0.4)
    assert v.tolist() == list(ref[:2]) and w.tolist() == list(ref[2:])


def test_english_throttle_scales_the_spin_and_nothing_else():
    v1, w1 = _initial(CUE)
    v2, w2 = _initial(CueParams(english_throttle=0.5))
    assert v2.tolist() == v1.tolist()
    assert w2 == pytest.approx(0.5 * w1, rel=1e-15)
    _, w0 = _initial(CueParams(english_throttle=0.0))
    assert np.all(w0 == 0)


def test_squirt_throttle_scales_the_deflection_angle():
    phi = 30.0
    for throttle in (0.0, 0.5, 2.0):
        v, _ = _initial(CueParams(squirt_throttle=throttle), phi=phi)
        deflection = math.atan2(v[1], v[0]) - math.radians(phi)
        expected = squirt_angle(P.m, CUE.end_mass, 0.3, 1.0) * throttle
        assert deflection == pytest.approx(expected, abs=1e-12)
    assert squirt_angle(P.m, CUE.end_mass, 0.3, 1.0) < 0  # left english (a > 0) squirts right


def test_ball_params_have_no_unused_ball_ball_friction():
    assert not hasattr(P, "u_b")
    with pytest.raises(TypeError):
        BallParams(u_b=0.05)
