"""Cue strike: the instantaneous, point-like stick-ball model.

Alciatore, TP A-30 (billiards.colostate.edu/technical_proofs/new/TP_A-30.pdf),
as in pooltool 0.6.0 ``InstantaneousPoint``, with squirt from TP A-31.

A shot is ``(V0, phi, theta, a, b)``: V0 the cue speed (m/s), phi the aiming
direction (degrees counter-clockwise from +x), theta the cue elevation
(degrees), a and b the tip offsets from the ball centre as fractions of R
(a > 0 hits left of centre, giving left side spin; b > 0 above centre,
giving top spin). As in pooltool, a and b are used directly (no tip radius),
the vertical component of the ball velocity is dropped, the squirt angle is
scaled by ``squirt_throttle`` and the spin by ``english_throttle`` (both 1 by
default: the model as derived).
"""

from __future__ import annotations

import math

from numba import njit

from ...params import P_CUE_END_M, P_CUE_M, P_ENGLISH_THROTTLE, P_M, P_R, P_SQUIRT_THROTTLE
from ...state import SLIDING


@njit(cache=True)
def squirt_angle(m: float, end_mass: float, a: float, throttle: float) -> float:
    """Cue-ball deflection (rad) from an off-centre hit (TP A-31); positive = left."""
    A = 1.0 - a * a
    return -throttle * math.atan2(2.5 * a * math.sqrt(A), 1.0 + m / end_mass + 2.5 * A)


@njit(cache=True)
def strike_velocity(m: float, M: float, R: float, end_mass: float,
                    V0: float, phi_deg: float, theta_deg: float, a: float, b: float,
                    english_throttle: float = 1.0, squirt_throttle: float = 1.0):
    """Ball velocity (vx, vy) in m/s and spin (wx, wy, wz) in rad/s just after the strike."""
    theta = theta_deg * math.pi / 180.0
    phi = phi_deg * math.pi / 180.0
    # contact point in the ball frame: (a, c, b) * R, after tilting the cue by theta
    cue_c = math.sqrt(max(0.0, 1.0 - a * a - b * b))
    qa = R * a
    qc = R * (math.cos(theta) * cue_c - math.sin(theta) * b)
    qb = R * (math.sin(theta) * cue_c + math.cos(theta) * b)
    I_m = 0.4 * R * R
    ct, st = math.cos(theta), math.sin(theta)
    temp = qa * qa + (qb * ct) ** 2 + (qc * st) ** 2 - 2.0 * qb * qc * ct * st
    v = 2.0 * V0 / (1.0 + m / M + temp / I_m)
    # ball frame: the cue points along -y
    vBy = -v * ct
    wBx = v / I_m * (-qc * st + qb * ct)
    wBy = v / I_m * (qa * st)
    wBz = v / I_m * (-qa * ct)
    rot = phi + math.pi / 2.0
    cr, sr = math.cos(rot), math.sin(rot)
    vx = -sr * vBy
    vy = cr * vBy
    wx = cr * wBx - sr * wBy
    wy = sr * wBx + cr * wBy
    # squirt rotates the velocity, not the spin
    alpha = squirt_angle(m, end_mass, a, squirt_throttle)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return (ca * vx - sa * vy, sa * vx + ca * vy,
            wx * english_throttle, wy * english_throttle, wBz * english_throttle)


@njit(cache=True)
def resolve(vel, spin, motion, i: int, strike, params) -> None:
    """Strike ball i with ``strike`` = (V0, phi, theta, a, b); it starts sliding."""
    vx, vy, wx, wy, wz = strike_velocity(
        params[P_M], params[P_CUE_M], params[P_R], params[P_CUE_END_M],
        strike[0], strike[1], strike[2], strike[3], strike[4],
        params[P_ENGLISH_THROTTLE], params[P_SQUIRT_THROTTLE])
    vel[i, 0] = vx
    vel[i, 1] = vy
    spin[i, 0] = wx
    spin[i, 1] = wy
    spin[i, 2] = wz
    motion[i] = SLIDING
