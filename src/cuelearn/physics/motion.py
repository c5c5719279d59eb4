"""Closed-form ball motion on the cloth between events, and transition times.

Equations of motion of pooltool 0.6.0 (Kiefl, "pooltool theory", 2020, after
Leckie & Greenspan 2006 and Han 2005):

* sliding: the contact point slips with velocity ``u = v + R (z x w)`` and
  kinetic friction ``u_s m g`` acts against ``u``:
  ``r(t) = r0 + v0 t - 1/2 u_s g t^2 u_hat``, ``v(t) = v0 - u_s g t u_hat``,
  ``w_xy(t) = w0_xy - 5/(2R) u_s g t (u_hat x z)``; slip ends (rolling) after
  ``2 |u0| / (7 u_s g)``.
* rolling: ``r(t) = r0 + v0 t - 1/2 u_r g t^2 v_hat``, ``w_xy = (z x v) / R``,
  stops after ``|v0| / (u_r g)``.
* spinning (and the z-spin in every state): ``|w_z|`` decays at
  ``5 u_sp g / (2R)``, stopping after ``|w_z| 2R / (5 u_sp g)``.

All functions are compiled with numba and act on one row of the
struct-of-arrays state in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import P_G, P_M, P_R, P_U_R, P_U_S, P_U_SP
from .state import POCKETED, ROLLING, SLIDING, SPINNING, STATIONARY

# pooltool's EPS (100 machine epsilons) below which a z-spin counts as zero.
SPIN_EPS = np.finfo(np.float64).eps * 100


@njit(cache=True, inline="always")
def translating(m: int) -> bool:
    """True for the motion states in which a ball's centre moves."""
    return m == SLIDING or m == ROLLING


@njit(cache=True, inline="always")
def slip_velocity(vx: float, vy: float, wx: float, wy: float, R: float):
    """Velocity (m/s) of the ball's contact point with the cloth."""
    return vx - R * wy, vy + R * wx


@njit(cache=True, inline="always")
def friction_direction(ux: float, uy: float, vx: float, vy: float):
    """Unit vector along which cloth friction opposes the motion: the slip
    direction; with no slip, the velocity direction (pooltool's convention);
    (0, 0) for a ball that neither slips nor moves."""
    un = math.sqrt(ux * ux + uy * uy)
    if un > 0.0:
        return ux / un, uy / un
    vn = math.sqrt(vx * vx + vy * vy)
    if vn > 0.0:
        return vx / vn, vy / vn
    return 0.0, 0.0


@njit(cache=True)
def slide_time(vx: float, vy: float, wx: float, wy: float, R: float, u_s: float, g: float) -> float:
    if u_s == 0.0:
        return np.inf
    ux, uy = slip_velocity(vx, vy, wx, wy, R)
    return 2.0 * math.sqrt(ux * ux + uy * uy) / (7.0 * u_s * g)


@njit(cache=True)
def roll_time(vx: float, vy: float, u_r: float, g: float) -> float:
    if u_r == 0.0:
        return np.inf
    return math.sqrt(vx * vx + vy * vy) / (u_r * g)


@njit(cache=True)
def spin_time(wz: float, R: float, u_sp: float, g: float) -> float:
    if u_sp == 0.0:
        return np.inf
    return abs(wz) * 2.0 / 5.0 * R / u_sp / g


@njit(cache=True)
def decay_z_spin(wz: float, R: float, u_sp: float, g: float, t: float) -> float:
    """z-spin after t seconds of spinning friction; never decays past zero."""
    if t == 0.0 or abs(wz) < SPIN_EPS:
        return wz
    alpha = 5.0 * u_sp * g / (2.0 * R)
    if t > abs(wz) / alpha:
        t = abs(wz) / alpha
    return wz - alpha * t if wz > 0 else wz + alpha * t


@njit(cache=True)
def next_transition(motion: int, vel: np.ndarray, spin: np.ndarray, i: int, params: np.ndarray):
    """(time offset in s, motion state after) of ball i's next motion transition."""
    R = params[P_R]
    g = params[P_G]
    if motion == STATIONARY or motion == POCKETED:
        return np.inf, motion
    if motion == SPINNING:
        return spin_time(spin[i, 2], R, params[P_U_SP], g), STATIONARY
    if motion == ROLLING:
        t_roll = roll_time(vel[i, 0], vel[i, 1], params[P_U_R], g)
        t_spin = spin_time(spin[i, 2], R, params[P_U_SP], g)
        return t_roll, (SPINNING if t_spin > t_roll else STATIONARY)
    # sliding
    return slide_time(vel[i, 0], vel[i, 1], spin[i, 0], spin[i, 1], R, params[P_U_S], g), ROLLING


@njit(cache=True)
def _slide(pos, vel, spin, i, R, u_s, u_sp, g, t):
    if t == 0.0:
        return
    vx, vy = vel[i, 0], vel[i, 1]
    wx, wy = spin[i, 0], spin[i, 1]
    sx, sy = slip_velocity(vx, vy, wx, wy, R)
    ux, uy = friction_direction(sx, sy, vx, vy)
    k = u_s * g * t
    pos[i, 0] += vx * t - 0.5 * k * t * ux
    pos[i, 1] += vy * t - 0.5 * k * t * uy
    vel[i, 0] = vx - k * ux
    vel[i, 1] = vy - k * uy
    kw = 2.5 / R * k
    # w_xy -= 5/(2R) u_s g t (u_hat x z);  u_hat x z = (uy, -ux)
    spin[i, 0] = wx - kw * uy
    spin[i, 1] = wy + kw * ux
    spin[i, 2] = decay_z_spin(spin[i, 2], R, u_sp, g, t)


@njit(cache=True)
def _roll(pos, vel, spin, i, R, u_r, u_sp, g, t):
    if t == 0.0:
        return
    vx, vy = vel[i, 0], vel[i, 1]
    hx, hy = friction_direction(vx, vy, vx, vy)
    k = u_r * g * t
    pos[i, 0] += vx * t - 0.5 * k * t * hx
    pos[i, 1] += vy * t - 0.5 * k * t * hy
    nvx = vx - k * hx
    nvy = vy - k * hy
    vel[i, 0] = nvx
    vel[i, 1] = nvy
    spin[i, 0] = -nvy / R
    spin[i, 1] = nvx / R
    spin[i, 2] = decay_z_spin(spin[i, 2], R, u_sp, g, t)


@njit(cache=True)
def evolve(pos, vel, spin, motion: int, i: int, t: float, params: np.ndarray) -> None:
    """Advance ball i by t seconds from its current state (in place).

    Like pooltool's ``evolve_ball_motion``: if t overshoots a transition (only
    ever by rounding) the motion carries on in the next state. The stored motion
    code is the caller's business: transitions are events.
    """
    if motion == STATIONARY or motion == POCKETED or t <= 0.0:
        return
    R = params[P_R]
    g = params[P_G]
    u_s = params[P_U_S]
    u_r = params[P_U_R]
    u_sp = params[P_U_SP]
    if motion == SLIDING:
        ts = slide_time(vel[i, 0], vel[i, 1], spin[i, 0], spin[i, 1], R, u_s, g)
        if t >= ts:
            _slide(pos, vel, spin, i, R, u_s, u_sp, g, ts)
            motion = ROLLING
            t -= ts
        else:
            _slide(pos, vel, spin, i, R, u_s, u_sp, g, t)
            return
    if motion == ROLLING:
        tr = roll_time(vel[i, 0], vel[i, 1], u_r, g)
        if t >= tr:
            _roll(pos, vel, spin, i, R, u_r, u_sp, g, tr)
            motion = SPINNING
            t -= tr
        else:
            _roll(pos, vel, spin, i, R, u_r, u_sp, g, t)
            return
    if motion == SPINNING:
        spin[i, 2] = decay_z_spin(spin[i, 2], R, u_sp, g, t)


@njit(cache=True)
def trajectory(pos, vel, spin, motion: int, i: int, params: np.ndarray):
    """Position polynomial of ball i until its next transition:
    ``r(tau) = c + b tau + a tau^2`` -> (ax, ay, bx, by, cx, cy)."""
    cx, cy = pos[i, 0], pos[i, 1]
    if motion != SLIDING and motion != ROLLING:
        return 0.0, 0.0, 0.0, 0.0, cx, cy
    vx, vy = vel[i, 0], vel[i, 1]
    g = params[P_G]
    if motion == SLIDING:
        sx, sy = slip_velocity(vx, vy, spin[i, 0], spin[i, 1], params[P_R])
        mu = params[P_U_S]
    else:
        sx, sy = vx, vy
        mu = params[P_U_R]
    ux, uy = friction_direction(sx, sy, vx, vy)
    k = -0.5 * mu * g
    return k * ux, k * uy, vx, vy, cx, cy


@njit(cache=True)
def kinetic_energy(vel, spin, motion, params) -> float:
    """Total translational + rotational kinetic energy (J) of balls on the table."""
    m = params[P_M]
    R = params[P_R]
    inertia = 0.4 * m * R * R
    e = 0.0
    for i in range(vel.shape[0]):
        if motion[i] == POCKETED:
            continue
        e += 0.5 * m * (vel[i, 0] ** 2 + vel[i, 1] ** 2)
        e += 0.5 * inertia * (spin[i, 0] ** 2 + spin[i, 1] ** 2 + spin[i, 2] ** 2)
    return e
