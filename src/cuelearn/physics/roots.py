"""Root finding for the event detector: the first time a polynomial distance
function goes from positive (apart) to non-positive (in contact).

Every candidate event (ball-ball, ball-cushion, ball-jaw, ball-pocket) is the
first *descending* zero of a polynomial of degree <= 4 in the time offset
``tau`` on an interval ``(0, T]`` where the motion polynomials are valid
(``T`` is the earliest motion transition of the balls involved).

Instead of computing all four complex roots of the quartic and filtering them
with tolerances (pooltool's approach, after Orellana & De Michele 2020), the
interval is split at the real critical points of the polynomial (found the same
way, recursively, from the derivatives) into pieces on which it is monotonic.
A piece whose ends have opposite signs holds exactly one root, found by
safeguarded Newton-bisection. This never misses a sign change, however grazing,
and never reports a root where the polynomial does not change sign.

Polynomials are given as coefficient tuples ``(c4, c3, c2, c1, c0)`` meaning
``c4 t^4 + c3 t^3 + c2 t^2 + c1 t + c0``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = np.inf


@njit(cache=True, inline="always")
def poly4(c4: float, c3: float, c2: float, c1: float, c0: float, t: float) -> float:
    return (((c4 * t + c3) * t + c2) * t + c1) * t + c0


@njit(cache=True)
def _bracketed_root(
    c4: float, c3: float, c2: float, c1: float, c0: float, lo: float, hi: float, f_lo: float
) -> float:
    """Root of a polynomial that is monotonic on [lo, hi] with f(lo) > 0 >= f(hi).

    Safeguarded Newton: a Newton step that leaves the current bracket is
    replaced by bisection, so convergence is guaranteed and usually quadratic.
    """
    d3 = 4.0 * c4
    d2 = 3.0 * c3
    d1 = 2.0 * c2
    t = 0.5 * (lo + hi)
    for _ in range(200):
        f = poly4(c4, c3, c2, c1, c0, t)
        if f > 0.0:
            lo = t
        elif f < 0.0:
            hi = t
        else:
            return t
        tol = 1e-16 + 4.0 * 2.220446049250313e-16 * abs(t)
        if hi - lo <= tol:
            break
        df = ((d3 * t + d2) * t + d1) * t + c1
        t_new = t - f / df if df != 0.0 else 0.5 * (lo + hi)
        if not (lo < t_new < hi):
            t_new = 0.5 * (lo + hi)
        if abs(t_new - t) <= tol:
            t = t_new
            break
        t = t_new
    return t


# The roots found are returned as (count, r0, r1[, r2]) tuples, not written
# into scratch arrays: an array allocated per call, and the reference counting
# of arrays passed between calls, were a fifth of the event loop's time.


@njit(cache=True)
def _quadratic_sign_changes(a: float, b: float, c: float, T: float):
    """Real roots of a t^2 + b t + c strictly inside (0, T), sorted: (count, r0, r1)."""
    if a == 0.0:
        if b != 0.0:
            r = -c / b
            if 0.0 < r < T:
                return 1, r, 0.0
        return 0, 0.0, 0.0
    disc = b * b - 4.0 * a * c
    if disc <= 0.0:
        return 0, 0.0, 0.0  # a double root is a touch, not a crossing
    sq = math.sqrt(disc)
    # Numerically stable pair (no cancellation between -b and sq).
    q = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
    r1 = q / a
    r2 = c / q if q != 0.0 else r1
    if r1 > r2:
        r1, r2 = r2, r1
    n = 0
    o0 = 0.0
    o1 = 0.0
    if 0.0 < r1 < T:
        o0 = r1
        n = 1
    if 0.0 < r2 < T and r2 != r1:
        if n == 0:
            o0 = r2
        else:
            o1 = r2
        n += 1
    return n, o0, o1


@njit(cache=True)
def _cubic_critical_split(c3: float, c2: float, c1: float, c0: float, T: float):
    """Sign-change roots in (0, T) of the cubic c3 t^3 + c2 t^2 + c1 t + c0, sorted:
    (count, r0, r1, r2)."""
    if c3 == 0.0:
        n, q0, q1 = _quadratic_sign_changes(c2, c1, c0, T)
        return n, q0, q1, 0.0
    nc, k0, k1 = _quadratic_sign_changes(3.0 * c3, 2.0 * c2, c1, T)
    n = 0
    o0 = 0.0
    o1 = 0.0
    o2 = 0.0
    last = 0.0
    lo = 0.0
    f_lo = c0
    for k in range(nc + 1):
        hi = (k0 if k == 0 else k1) if k < nc else T
        f_hi = poly4(0.0, c3, c2, c1, c0, hi)
        if (f_lo > 0.0 and f_hi <= 0.0) or (f_lo < 0.0 and f_hi >= 0.0):
            if f_lo > 0.0:
                r = _bracketed_root(0.0, c3, c2, c1, c0, lo, hi, f_lo)
            else:
                r = _bracketed_root(0.0, -c3, -c2, -c1, -c0, lo, hi, -f_lo)
            if 0.0 < r < T and (n == 0 or r > last):
                if n == 0:
                    o0 = r
                elif n == 1:
                    o1 = r
                else:
                    o2 = r
                last = r
                n += 1
        lo = hi
        f_lo = f_hi
    return n, o0, o1, o2


@njit(cache=True)
def first_descending_root(c4: float, c3: float, c2: float, c1: float, c0: float, T: float) -> float:
    """First time in (0, T] where the polynomial goes from > 0 to <= 0.

    Returns ``inf`` if it never does. ``f(0) <= 0`` (in contact now) is not a
    descending crossing: whether that is an event depends on the approach
    velocity, which the caller decides; a later crossing (after the bodies
    separate, or after a ball comes round the end of a cushion segment it was
    already closer than R to) is found as usual.
    """
    if not (T > 0.0):
        return INF
    if T == INF:
        T = 1.0e4
    nc, k0, k1, k2 = _cubic_critical_split(4.0 * c4, 3.0 * c3, 2.0 * c2, c1, T)
    lo = 0.0
    f_lo = c0
    for k in range(nc + 1):
        hi = (k0 if k == 0 else (k1 if k == 1 else k2)) if k < nc else T
        f_hi = poly4(c4, c3, c2, c1, c0, hi)
        if f_lo > 0.0 and f_hi <= 0.0:
            return _bracketed_root(c4, c3, c2, c1, c0, lo, hi, f_lo)
        lo = hi
        f_lo = f_hi
    return INF
