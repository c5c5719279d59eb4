"""Frictional, inelastic, equal-mass ball-ball collision.

pooltool 0.6.0 ``FrictionalInelastic``, after Alciatore's technical proofs
TP A-5, A-6 and A-14 (billiards.colostate.edu/technical_proofs):

* normal velocities: ``v1n' = ((1-e) v1n + (1+e) v2n)/2`` and symmetrically
  (restitution e = e_b);
* a tangential impulse from ball-ball friction ``u_b = a + b exp(-c v_rel)``
  (TP A-14's fit: a = 9.951e-3, b = 0.108, c = 1.088, with v_rel the relative
  tangential surface speed at contact), bounded by the no-slip outcome
  (``dv_t = -(1/7) u_c``, ``dw = -(5/14)(n x dv / R + w1 + w2)``) when friction
  would reverse the slip.

The frame is rotated so the line of centres is +x; vectors are 3-D there
(spin has all three components) and the vertical velocity from throw is
dropped at the end, as in pooltool.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...params import P_E_B, P_R

ALCIATORE_A = 9.951e-3
ALCIATORE_B = 0.108
ALCIATORE_C = 1.088
_EPS = np.finfo(np.float64).eps * 100


@njit(cache=True)
def friction_coefficient(pos, vel, spin, i: int, j: int, R: float) -> float:
    """Alciatore's ball-ball friction for the current contact (dimensionless)."""
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    d = math.sqrt(dx * dx + dy * dy)
    nx, ny = dx / d, dy / d
    # tangential surface velocity of i at +n and of j at -n: v_t + w x (R d)
    vin = vel[i, 0] * nx + vel[i, 1] * ny
    vjn = vel[j, 0] * nx + vel[j, 1] * ny
    # w x (R n) with n = (nx, ny, 0): (-wz R ny, wz R nx, R (wx ny - wy nx))
    w1x, w1y, w1z = spin[i, 0], spin[i, 1], spin[i, 2]
    w2x, w2y, w2z = spin[j, 0], spin[j, 1], spin[j, 2]
    s1x = vel[i, 0] - vin * nx - w1z * R * ny
    s1y = vel[i, 1] - vin * ny + w1z * R * nx
    s1z = R * (w1x * ny - w1y * nx)
    s2x = vel[j, 0] - vjn * nx + w2z * R * ny
    s2y = vel[j, 1] - vjn * ny - w2z * R * nx
    s2z = -R * (w2x * ny - w2y * nx)
    rel = math.sqrt((s1x - s2x) ** 2 + (s1y - s2y) ** 2 + (s1z - s2z) ** 2)
    return ALCIATORE_A + ALCIATORE_B * math.exp(-ALCIATORE_C * rel)


@njit(cache=True)
def resolve(pos, vel, spin, i: int, j: int, params) -> None:
    R = params[P_R]
    e_b = params[P_E_B]
    u_b = friction_coefficient(pos, vel, spin, i, j, R)
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    theta = math.atan2(dy, dx)
    c, s = math.cos(theta), math.sin(theta)
    # rotate into the frame where the line of centres is +x (rotation by -theta)
    v1x = c * vel[i, 0] + s * vel[i, 1]
    v1y = -s * vel[i, 0] + c * vel[i, 1]
    v2x = c * vel[j, 0] + s * vel[j, 1]
    v2y = -s * vel[j, 0] + c * vel[j, 1]
    w1x = c * spin[i, 0] + s * spin[i, 1]
    w1y = -s * spin[i, 0] + c * spin[i, 1]
    w1z = spin[i, 2]
    w2x = c * spin[j, 0] + s * spin[j, 1]
    w2y = -s * spin[j, 0] + c * spin[j, 1]
    w2z = spin[j, 2]

    v1n = 0.5 * ((1.0 - e_b) * v1x + (1.0 + e_b) * v2x)
    v2n = 0.5 * ((1.0 + e_b) * v1x + (1.0 - e_b) * v2x)
    dvn = abs(v2n - v1n)
    # normal spin components are unchanged; work with the tangential parts
    w1n, w2n = w1x, w2x
    # contact-point velocities (normal components removed): v + w x (+-R x_hat)
    # w x (R x_hat) = (0, R wz, -R wy)
    c1y, c1z = v1y + R * w1z, -R * w1y
    c2y, c2z = v2y - R * w2z, R * w2y
    uy, uz = c1y - c2y, c1z - c2z
    un = math.sqrt(uy * uy + uz * uz)
    slip_ok = False
    if un > _EPS:
        # sliding friction impulse on ball 1, opposite the contact slip
        d1y = -u_b * dvn * uy / un
        d1z = -u_b * dvn * uz / un
        # dw1 = 5/(2R) x_hat x dv1 = 5/(2R) (0, -d1z, d1y)
        k = 2.5 / R
        dw_y, dw_z = -k * d1z, k * d1y
        n1y, n1z = v1y + d1y, 0.0 + d1z
        n2y, n2z = v2y - d1y, 0.0 - d1z
        m1y, m1z = w1y + dw_y, w1z + dw_z
        m2y, m2z = w2y + dw_y, w2z + dw_z
        sy = (n1y + R * m1z) - (n2y - R * m2z)
        sz = (n1z - R * m1y) - (n2z + R * m2y)
        slip_ok = (uy * sy + uz * sz) > 0.0
    if not slip_ok:
        # no-slip outcome: dv1 = -(1/7)(v1 - v2 + R (w1 + w2) x x_hat)
        # (w x x_hat) = (0, wz, -wy)
        wsy, wsz = w1y + w2y, w1z + w2z
        d1y = -(1.0 / 7.0) * ((v1y - v2y) + R * wsz)
        d1z = -(1.0 / 7.0) * (-R * wsy)
        # dw1 = -(5/14)(x_hat x (v1 - v2)/R + w1 + w2); x_hat x (0, a, b) = (0, -b, a)
        dw_y = -(5.0 / 14.0) * (0.0 + wsy)
        dw_z = -(5.0 / 14.0) * ((v1y - v2y) / R + wsz)
        n1y = v1y + d1y
        n2y = v2y - d1y
        m1y, m1z = w1y + dw_y, w1z + dw_z
        m2y, m2z = w2y + dw_y, w2z + dw_z
    # (vertical velocity components d1z are dropped, as in pooltool)
    # rotate back by +theta
    vel[i, 0] = c * v1n - s * n1y
    vel[i, 1] = s * v1n + c * n1y
    vel[j, 0] = c * v2n - s * n2y
    vel[j, 1] = s * v2n + c * n2y
    spin[i, 0] = c * w1n - s * m1y
    spin[i, 1] = s * w1n + c * m1y
    spin[i, 2] = m1z
    spin[j, 0] = c * w2n - s * m2y
    spin[j, 1] = s * w2n + c * m2y
    spin[j, 2] = m2z
