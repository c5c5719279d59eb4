"""Ball-cushion collision after Inhwan Han (2005), "Dynamics in carom and
three cushion billiards", J. Mech. Sci. Technol. 19(4), 976-984, as
implemented by pooltool 0.6.0 (``han_2005/model.py``).

The cushion touches the ball at height ``h`` above the cloth, at the angle
``theta_a = asin(h/R - 1)`` above the ball's equator. In the cushion frame
(x along the contact normal, into the cushion) the slip velocities at the
contact point are Han's Eqs. 14; the normal impulse ``PzE = (1 + e) m vx cos(theta_a)``
(Eqs. 17, 20 with c = -vx cos(theta_a)); the tangential impulse either stops
the slip (Eqs. 18) or is Coulomb-bounded by ``f_c PzE`` (Eqs. 19); Eqs. 21-22
rotate the impulse into the rail frame and Eqs. 23 update v and w. The
vertical impulse is discarded (balls stay on the cloth).
"""

from __future__ import annotations

import math

from numba import njit

from ...params import P_CUSHION_H, P_E_C, P_F_C, P_M, P_R


@njit(cache=True)
def resolve(vel, spin, i: int, nx: float, ny: float, params) -> None:
    """Apply the cushion impulse to ball i; (nx, ny) is the unit contact normal,
    any sign (it is turned to point along the ball's velocity, into the cushion).
    Contact height h is the table's cushion height; e_c, f_c the ball's."""
    R = params[P_R]
    m = params[P_M]
    h = params[P_CUSHION_H]
    e_c = params[P_E_C]
    f_c = params[P_F_C]
    if nx * vel[i, 0] + ny * vel[i, 1] < 0.0:
        nx, ny = -nx, -ny
    psi = math.atan2(ny, nx)
    c, s = math.cos(psi), math.sin(psi)
    # into the cushion frame (rotation by -psi)
    vx = c * vel[i, 0] + s * vel[i, 1]
    vy = -s * vel[i, 0] + c * vel[i, 1]
    wx = c * spin[i, 0] + s * spin[i, 1]
    wy = -s * spin[i, 0] + c * spin[i, 1]
    wz = spin[i, 2]

    theta_a = math.asin(h / R - 1.0)
    sin_a, cos_a = math.sin(theta_a), math.cos(theta_a)
    # Eqs. 14: slip at the contact point (vz = 0)
    sx = vx * sin_a + R * wy
    sy = -vy - R * wz * cos_a + R * wx * sin_a
    cc = -vx * cos_a
    # Eqs. 16
    inertia = 0.4 * m * R * R
    A = 3.5 / m
    B = 1.0 / m
    # Eqs. 17 & 20
    PzE = -(1.0 + e_c) * cc / B
    s0 = math.sqrt(sx * sx + sy * sy)
    PzS = s0 / A
    if PzS <= f_c * PzE:
        # Eqs. 18: the slip stops during the impact
        PxE = sx / A
        PyE = sy / A
    else:
        # Eqs. 19: sliding throughout
        PxE = f_c * PzE * sx / s0
        PyE = f_c * PzE * sy / s0
    # Eqs. 21 & 22
    PX = -PxE * sin_a - PzE * cos_a
    PY = PyE
    PZ = PxE * cos_a - PzE * sin_a
    # Eqs. 23
    vx += PX / m
    vy += PY / m
    wx += -R / inertia * PY * sin_a
    wy += R / inertia * (PX * sin_a - PZ * cos_a)
    wz += R / inertia * PY * cos_a
    # back to the table frame (rotation by +psi)
    vel[i, 0] = c * vx - s * vy
    vel[i, 1] = s * vx + c * vy
    spin[i, 0] = c * wx - s * wy
    spin[i, 1] = s * wx + c * wy
    spin[i, 2] = wz
