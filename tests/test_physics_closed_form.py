"""The simulator against closed-form results of the motion and collision models."""

import math

import numpy as np
import pytest

from cuelearn.physics import (BallParams, BallState, CueParams, Models, ROLLING, STATIONARY, Strike, get_table,
                              simulate)
from cuelearn.physics.engine import EV_BALL_BALL, EV_CUSHION, EV_TRANSITION

P = BallParams()
TABLE = get_table("pool-7ft")


def _transitions(result, ball=0):
    ev = result.events
    return [(ev.time[k], ev.other[k]) for k in range(len(ev)) if ev.kind[k] == EV_TRANSITION and ev.ball[k] == ball]


def test_centre_ball_strike_speed_matches_instantaneous_point_model():
    V0 = 1.0
    res = simulate(TABLE, BallState.at_rest(["cue"], [[0.5, 0.3]]), Strike("cue", V0=V0, phi=90.0))
    v = res.events.initial.vel[0]
    expected = 2 * V0 / (1 + P.m / CueParams().M)  # TP A-30 with a = b = 0
    assert v[0] == pytest.approx(0.0, abs=1e-12)
    assert v[1] == pytest.approx(expected, rel=1e-12)
    assert np.all(res.events.initial.spin[0] == 0)


def test_centre_ball_slides_then_rolls_at_five_sevenths_and_stops_at_predicted_distance():
    v0 = 0.5
    state = BallState.from_arrays(["cue"], [[0.5, 0.3]], vel=[[0.0, v0]])
    res = simulate(TABLE, state)
    (t_roll, to1), (t_stop, to2) = _transitions(res)
    g, u_s, u_r = P.g, P.u_s, P.u_r
    t_slide = 2 * v0 / (7 * u_s * g)
    assert to1 == ROLLING and to2 == STATIONARY
    assert t_roll == pytest.approx(t_slide, rel=1e-12)
    at_roll = res.events.state_at(t_roll)
    assert at_roll.vel[0, 1] == pytest.approx(5 / 7 * v0, rel=1e-12)
    assert at_roll.spin[0, 0] == pytest.approx(-5 / 7 * v0 / P.R, rel=1e-9)  # rolling: w = z x v / R
    v_roll = 5 / 7 * v0
    assert t_stop == pytest.approx(t_slide + v_roll / (u_r * g), rel=1e-12)
    distance = v0 * t_slide - 0.5 * u_s * g * t_slide**2 + v_roll**2 / (2 * u_r * g)
    assert res.state.pos[0, 1] - 0.3 == pytest.approx(distance, rel=1e-12)
    assert res.state.pos[0, 0] == pytest.approx(0.5, abs=1e-15)
    assert res.n_events == 2


def test_head_on_stun_shot_transfers_the_velocity():
    # sliding, no spin, object ball 1 mm away: a stun shot
    gap = 1e-3
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 0.5 + 2 * P.R + gap]], vel=[[0.0, 1.5], [0.0, 0.0]])
    res = simulate(TABLE, state, models=Models(ball_ball="frictionless-elastic"))
    ev = res.events
    k = int(np.flatnonzero(ev.kind == EV_BALL_BALL)[0])
    before = ev.state_at(ev.time[k] - 1e-12)
    cue_after, obj_after = ev.post_state[k, 0], ev.post_state[k, 1]
    assert cue_after[2] == pytest.approx(0.0, abs=1e-9) and cue_after[3] == pytest.approx(0.0, abs=1e-9)
    assert obj_after[3] == pytest.approx(before.vel[0, 1], rel=1e-9)


def test_frictional_inelastic_head_on_splits_velocity_by_restitution():
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [0.5, 0.5 + 2 * P.R + 1e-3]], vel=[[0.0, 1.5], [0.0, 0.0]])
    res = simulate(TABLE, state, models=Models(ball_ball="frictional-inelastic"))
    ev = res.events
    k = int(np.flatnonzero(ev.kind == EV_BALL_BALL)[0])
    v = ev.state_at(ev.time[k] - 1e-12).vel[0, 1]
    e = P.e_b
    assert ev.post_state[k, 0, 3] == pytest.approx((1 - e) / 2 * v, rel=1e-9)
    assert ev.post_state[k, 1, 3] == pytest.approx((1 + e) / 2 * v, rel=1e-9)


@pytest.mark.parametrize("offset_radii", [0.3, 0.8, 1.2, 1.7])
def test_sliding_cue_ball_leaves_a_cut_at_90_degrees(offset_radii):
    x_obj = 0.5 + offset_radii * P.R
    state = BallState.from_arrays(["cue", "1"], [[0.5, 0.5], [x_obj, 0.5 + 2 * P.R + 2e-3]], vel=[[0.0, 2.0], [0, 0]])
    res = simulate(TABLE, state, models=Models(ball_ball="frictionless-elastic"))
    ev = res.events
    k = int(np.flatnonzero(ev.kind == EV_BALL_BALL)[0])
    vc, vo = ev.post_state[k, 0, 2:4], ev.post_state[k, 1, 2:4]
    cos = np.dot(vc, vo) / (np.linalg.norm(vc) * np.linalg.norm(vo))
    assert abs(cos) < 1e-9


def _han_2005_reference(v, w, R, m, h, e, mu):
    """Han (2005) Eqs. 14-23 in the cushion frame (x into the cushion), written
    out independently of the simulator."""
    th = math.asin(h / R - 1)
    sx = v[0] * math.sin(th) + R * w[1]
    sy = -v[1] - R * w[2] * math.cos(th) + R * w[0] * math.sin(th)
    c = -v[0] * math.cos(th)
    I = 2 / 5 * m * R**2
    A, B = 7 / (2 * m), 1 / m
    PzE = -(1 + e) * c / B
    s0 = math.hypot(sx, sy)
    if s0 / A <= mu * PzE:
        PxE, PyE = sx / A, sy / A
    else:
        PxE, PyE = mu * PzE * sx / s0, mu * PzE * sy / s0
    PX = -PxE * math.sin(th) - PzE * math.cos(th)
    PY = PyE
    PZ = PxE * math.cos(th) - PzE * math.sin(th)
    v2 = np.array([v[0] + PX / m, v[1] + PY / m])
    w2 = np.array([w[0] - R / I * PY * math.sin(th), w[1] + R / I * (PX * math.sin(th) - PZ * math.cos(th)),
                   w[2] + R / I * PY * math.cos(th)])
    return v2, w2


@pytest.mark.parametrize("vx,vy,wx,wy,wz", [(0.0, -1.0, 0, 0, 0), (0.6, -1.2, 10.0, 5.0, 20.0), (-0.3, -2.0, 0, 0, -30.0)])
def test_cushion_rebound_equals_han_2005(vx, vy, wx, wy, wz):
    # ball heading for the bottom rail (y = 0, segment "18"), 2 mm from contact
    y0 = P.R + 2e-3
    state = BallState.from_arrays(["cue"], [[0.5, y0]], vel=[[vx, vy]], spin=[[wx, wy, wz]])
    res = simulate(TABLE, state)
    ev = res.events
    k = int(np.flatnonzero(ev.kind == EV_CUSHION)[0])
    assert TABLE.linear_ids[ev.other[k]] == "18"
    pre = ev.state_at(ev.time[k] - 1e-13)
    # table frame -> cushion frame: the normal into the cushion is -y, so (x_c, y_c) = (-y, x)
    v_c = (-pre.vel[0, 1], pre.vel[0, 0])
    w_c = (-pre.spin[0, 1], pre.spin[0, 0], pre.spin[0, 2])
    v2, w2 = _han_2005_reference(v_c, w_c, P.R, P.m, TABLE.cushion_height, P.e_c, P.f_c)
    post = ev.post_state[k, 0]
    assert post[2] == pytest.approx(v2[1], abs=1e-9)
    assert post[3] == pytest.approx(-v2[0], abs=1e-9)
    assert post[4] == pytest.approx(w2[1], abs=1e-7)
    assert post[5] == pytest.approx(-w2[0], abs=1e-7)
    assert post[6] == pytest.approx(w2[2], abs=1e-7)
    assert post[3] > 0  # it rebounds


def test_spin_decays_in_the_predicted_time():
    wz = 25.0
    res = simulate(TABLE, BallState.from_arrays(["cue"], [[0.5, 1.0]], spin=[[0.0, 0.0, wz]]))
    t_spin = abs(wz) * 2 * P.R / (5 * P.u_sp * P.g)
    trans = _transitions(res)
    assert trans[-1][1] == STATIONARY
    assert trans[-1][0] == pytest.approx(t_spin, rel=1e-12)
    half = res.events.state_at(t_spin / 2)
    assert half.spin[0, 2] == pytest.approx(wz / 2, rel=1e-9)
    assert np.all(res.state.pos[0] == [0.5, 1.0])


def test_rolling_ball_with_side_spin_keeps_spinning_after_it_stops():
    v0 = 0.3
    state = BallState.from_arrays(["cue"], [[0.5, 0.5]], vel=[[0.0, v0]], spin=[[-v0 / P.R, 0.0, 40.0]])
    res = simulate(TABLE, state)
    kinds = [to for _, to in _transitions(res)]
    assert kinds[-2:] == [1, 0]  # rolling -> spinning -> stationary


@pytest.mark.parametrize("v0, w0", [((0.3, 1.0), (12.0, -20.0, 5.0)),    # side and top spin, cut direction
                                    ((0.0, 1.5), (60.0, 0.0, 0.0)),       # backspin (draw): slip ahead of v
                                    ((-0.8, 0.2), (-10.0, -35.0, -40.0))])  # follow with side spin
def test_sliding_ball_with_spin_follows_the_closed_form_of_the_slide(v0, w0):
    """Slide phase with spin: contact-point velocity u = v + R (z x w) shrinks
    along a fixed direction at (7/2) u_s g, so rolling starts after
    2 |u0| / (7 u_s g) with velocity v0 - (2/7) u0; the centre moves on
    r0 + v0 t - 1/2 u_s g t^2 u_hat meanwhile."""
    R, g, u_s = P.R, P.g, P.u_s
    r0 = np.array([0.5, 1.0])
    v0, w0 = np.array(v0), np.array(w0)
    u0 = np.array([v0[0] - R * w0[1], v0[1] + R * w0[0]])
    uhat = u0 / np.linalg.norm(u0)
    t_slide = 2 * np.linalg.norm(u0) / (7 * u_s * g)
    res = simulate(TABLE, BallState.from_arrays(["cue"], [r0], vel=[v0], spin=[w0]))
    (t_roll, to), *_ = _transitions(res)
    assert to == ROLLING
    assert t_roll == pytest.approx(t_slide, rel=1e-12)
    for t in (0.25 * t_slide, 0.5 * t_slide, 0.9 * t_slide):
        s = res.events.state_at(t)
        v, w = s.vel[0], s.spin[0]
        u = np.array([v[0] - R * w[1], v[1] + R * w[0]])
        np.testing.assert_allclose(u, u0 * (1 - t / t_slide), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(v, v0 - u_s * g * t * uhat, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s.pos[0], r0 + v0 * t - 0.5 * u_s * g * t ** 2 * uhat, rtol=1e-12, atol=1e-12)
    k = int(np.flatnonzero(res.events.kind == EV_TRANSITION)[0])
    post = res.events.post_state[k, 0]  # x, y, vx, vy, wx, wy, wz at the start of rolling
    np.testing.assert_allclose(post[2:4], v0 - 2 / 7 * u0, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(post[0:2], r0 + v0 * t_slide - 0.5 * u_s * g * t_slide ** 2 * uhat, rtol=1e-12)
    # rolling without slip from there: w_xy = z x v / R
    np.testing.assert_allclose(post[4:6], [-post[3] / R, post[2] / R], rtol=1e-9)
