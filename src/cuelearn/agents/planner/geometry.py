"""Shot geometry for the planner, compiled with numba.

Frame and units are the physics' (metres, radians counter-clockwise from +x).

* **Pocket windows** (:func:`pocket_windows`). For a red at P and a pocket,
  the directions in which the red's centre, moving in a straight line, enters
  the pocket circle (where the physics pots a ball) without coming within R of
  a cushion segment near that pocket (the jaw lines and the rails that lead
  to it) or within R + r of a rounded jaw tip of radius r. The directions
  tried span the cone the pocket circle subtends from P; the largest run of
  accepted ones is the window, its edges refined by bisection. The planner aims
  at the window's middle (a point inside the opening that the jaws allow,
  which near a rail or at a steep approach is not the pocket centre), and
  the window's half-width is the angular tolerance of the pot.
* **Direct shots** (:func:`shot_table`). For every red on the table and every
  pocket: the ghost ball G = P - 2R e (e the aim direction of the red), the
  cue angle from the white to G, the cut angle, the distances, whether the
  white's path (a disc of radius R swept from the white to G) and the red's
  path (swept from P to where it enters the pocket) touch no other ball, and
  an estimate of the chance the pot succeeds under the cue-angle noise:
  P = erf(h / (sigma sqrt 2)), h the window's half-width and sigma the
  spread of the red's direction, sigma^2 = (g sigma_phi)^2 + sigma_model^2,
  g = d(red direction)/d(cue angle) from the contact geometry (about the
  white-to-red distance over 2R cos(cut)).
* **Position values** (:func:`position_values`). The best direct shot's P
  from each of many tables (the states a simulated shot leaves), in parallel;
  the windows of reds that did not move are reused.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# columns of the per-(red, pocket) shot table
C_PROB, C_PHI, C_GAIN, C_L1, C_COSCUT, C_AIM, C_HALF, C_L2, C_CLEAR = range(9)
N_COLS = 9

N_SAMPLES = 15   # directions tried across a pocket's cone
N_BISECT = 6     # bisection steps per window edge


def pocket_elements(table, reach: float = 0.35):
    """Per pocket, the cushion pieces a ball heading into it can touch: the
    straight segments (x1, y1, x2, y2) and the rounded jaw tips (cx, cy, r)
    within ``reach`` m of its centre. Returns padded arrays
    (lines (6, L, 4), n_lines (6,), circles (6, C, 3), n_circles (6,))."""
    pk = table.pockets
    lines = []
    circs = []
    for k in range(pk.shape[0]):
        cx, cy = pk[k, 0], pk[k, 1]
        ls = []
        for row in table.linear:
            x1, y1, x2, y2 = row[:4]
            d = _np_point_segment(cx, cy, x1, y1, x2, y2)
            if d < reach:
                ls.append((x1, y1, x2, y2))
        cs = [tuple(row) for row in table.circular if math.hypot(row[0] - cx, row[1] - cy) < reach]
        lines.append(ls)
        circs.append(cs)
    L = max(len(x) for x in lines)
    C = max(1, max(len(x) for x in circs))
    la = np.zeros((pk.shape[0], L, 4))
    ca = np.zeros((pk.shape[0], C, 3))
    nl = np.zeros(pk.shape[0], dtype=np.int64)
    nc = np.zeros(pk.shape[0], dtype=np.int64)
    for k in range(pk.shape[0]):
        nl[k] = len(lines[k])
        nc[k] = len(circs[k])
        for i, s in enumerate(lines[k]):
            la[k, i] = s
        for i, c in enumerate(circs[k]):
            ca[k, i] = c
    return la, nl, ca, nc


def _np_point_segment(px, py, x1, y1, x2, y2) -> float:
    dx, dy = x2 - x1, y2 - y1
    L2 = dx * dx + dy * dy
    s = 0.0 if L2 <= 0 else min(1.0, max(0.0, ((px - x1) * dx + (py - y1) * dy) / L2))
    return math.hypot(px - x1 - s * dx, py - y1 - s * dy)


@njit(cache=True, inline="always")
def _point_segment2(px, py, x1, y1, x2, y2):
    """Squared distance from a point to a segment."""
    dx = x2 - x1
    dy = y2 - y1
    L2 = dx * dx + dy * dy
    s = 0.0
    if L2 > 0.0:
        s = ((px - x1) * dx + (py - y1) * dy) / L2
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
    ex = px - x1 - s * dx
    ey = py - y1 - s * dy
    return ex * ex + ey * ey


@njit(cache=True, inline="always")
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True)
def _segment_segment2(ax, ay, bx, by, cx, cy, dx, dy):
    """Squared distance between segments [a, b] and [c, d] (0 when they cross)."""
    r1 = _cross(bx - ax, by - ay, cx - ax, cy - ay)
    r2 = _cross(bx - ax, by - ay, dx - ax, dy - ay)
    r3 = _cross(dx - cx, dy - cy, ax - cx, ay - cy)
    r4 = _cross(dx - cx, dy - cy, bx - cx, by - cy)
    if ((r1 > 0.0 and r2 < 0.0) or (r1 < 0.0 and r2 > 0.0)) and ((r3 > 0.0 and r4 < 0.0) or (r3 < 0.0 and r4 > 0.0)):
        return 0.0
    d = _point_segment2(ax, ay, cx, cy, dx, dy)
    d = min(d, _point_segment2(bx, by, cx, cy, dx, dy))
    d = min(d, _point_segment2(cx, cy, ax, ay, bx, by))
    d = min(d, _point_segment2(dx, dy, ax, ay, bx, by))
    return d


@njit(cache=True)
def _entry(px, py, th, qx, qy, qr):
    """Distance along direction th from (px, py) to where the centre enters the
    pocket circle (q, qr); -1 when the ray misses it."""
    ex = math.cos(th)
    ey = math.sin(th)
    rx = px - qx
    ry = py - qy
    bb = ex * rx + ey * ry
    cc = rx * rx + ry * ry - qr * qr
    disc = bb * bb - cc
    if disc < 0.0:
        return -1.0
    t = -bb - math.sqrt(disc)
    if t < 0.0:
        return -1.0
    return t


@njit(cache=True)
def _line_hit(px, py, ex, ey, T, x1, y1, x2, y2, R):
    """True when a centre moving from p along the unit vector e for a distance T
    comes within R of the segment's line while it projects onto the segment
    (how the physics registers a straight-cushion hit; the ends are the jaw
    circles' business)."""
    ux = x2 - x1
    uy = y2 - y1
    L = math.sqrt(ux * ux + uy * uy)
    ux /= L
    uy /= L
    # s(t) = s0 + s1 t along the segment, d(t) = d0 + d1 t across it
    s0 = (px - x1) * ux + (py - y1) * uy
    s1 = ex * ux + ey * uy
    d0 = -(px - x1) * uy + (py - y1) * ux
    d1 = -ex * uy + ey * ux
    t_lo = 0.0
    t_hi = T
    if abs(s1) < 1e-15:
        if s0 < 0.0 or s0 > L:
            return False
    else:
        ta = (0.0 - s0) / s1
        tb = (L - s0) / s1
        if ta > tb:
            ta, tb = tb, ta
        t_lo = max(t_lo, ta)
        t_hi = min(t_hi, tb)
        if t_lo > t_hi:
            return False
    da = d0 + d1 * t_lo
    db = d0 + d1 * t_hi
    if (da > 0.0) != (db > 0.0):
        return True
    return min(abs(da), abs(db)) < R


@njit(cache=True)
def _path_ok(px, py, th, k, pockets, plines, npl, pcirc, npc, R):
    """Distance to the pocket-circle entry if the straight path in direction th
    clears the pocket's cushion pieces, else -1."""
    t = _entry(px, py, th, pockets[k, 0], pockets[k, 1], pockets[k, 2])
    if t < 0.0:
        return -1.0
    ex = math.cos(th)
    ey = math.sin(th)
    fx = px + t * ex
    fy = py + t * ey
    for i in range(npl[k]):
        s = plines[k, i]
        if _line_hit(px, py, ex, ey, t, s[0], s[1], s[2], s[3], R):
            return -1.0
    for i in range(npc[k]):
        c = pcirc[k, i]
        rr = R + c[2]
        if _point_segment2(c[0], c[1], px, py, fx, fy) < rr * rr:
            return -1.0
    return t


@njit(cache=True)
def window_one(px, py, k, pockets, plines, npl, pcirc, npc, R, n_samples, n_bisect):
    """(lo, hi, entry) of the window from (px, py) into pocket k (angles in
    radians about the direction of the pocket centre, unwrapped); lo = hi =
    NaN when no direction pots."""
    qx = pockets[k, 0]
    qy = pockets[k, 1]
    qr = pockets[k, 2]
    d = math.sqrt((qx - px) ** 2 + (qy - py) ** 2)
    if d <= qr:
        return np.nan, np.nan, 0.0
    thc = math.atan2(qy - py, qx - px)
    beta = math.asin(qr / d) * 0.999
    best_len = 0
    best_i = -1
    run = 0
    for i in range(n_samples):
        th = thc - beta + 2.0 * beta * i / (n_samples - 1)
        if _path_ok(px, py, th, k, pockets, plines, npl, pcirc, npc, R) >= 0.0:
            run += 1
            if run > best_len:
                best_len = run
                best_i = i
        else:
            run = 0
    if best_len == 0:
        return np.nan, np.nan, 0.0
    step = 2.0 * beta / (n_samples - 1)
    i_hi = best_i
    i_lo = best_i - best_len + 1
    lo = thc - beta + step * i_lo
    hi = thc - beta + step * i_hi
    # refine each edge between its last accepted and first rejected direction
    if i_lo > 0:
        a = lo - step  # rejected
        b = lo         # accepted
        for _ in range(n_bisect):
            m = 0.5 * (a + b)
            if _path_ok(px, py, m, k, pockets, plines, npl, pcirc, npc, R) >= 0.0:
                b = m
            else:
                a = m
        lo = b
    if i_hi < n_samples - 1:
        a = hi
        b = hi + step
        for _ in range(n_bisect):
            m = 0.5 * (a + b)
            if _path_ok(px, py, m, k, pockets, plines, npl, pcirc, npc, R) >= 0.0:
                a = m
            else:
                b = m
        hi = a
    mid = 0.5 * (lo + hi)
    t = _path_ok(px, py, mid, k, pockets, plines, npl, pcirc, npc, R)
    if t < 0.0:  # (a window that is not one run after all: keep its accepted edge)
        t = _path_ok(px, py, lo, k, pockets, plines, npl, pcirc, npc, R)
        hi = lo
    return lo, hi, t


@njit(cache=True)
def pocket_windows(reds, on, pockets, plines, npl, pcirc, npc, R, win):
    """Fill ``win`` (n, 6, 3) with (lo, hi, entry) for each red on the table and pocket."""
    n = reds.shape[0]
    for j in range(n):
        for k in range(pockets.shape[0]):
            if on[j]:
                lo, hi, t = window_one(reds[j, 0], reds[j, 1], k, pockets, plines, npl, pcirc, npc, R,
                                       N_SAMPLES, N_BISECT)
                win[j, k, 0] = lo
                win[j, k, 1] = hi
                win[j, k, 2] = t
            else:
                win[j, k, 0] = np.nan
                win[j, k, 1] = np.nan
                win[j, k, 2] = 0.0


@njit(cache=True, inline="always")
def _red_direction(wx, wy, phi, px, py, R):
    """Direction (rad) the red at p leaves in when the white at w is sent along
    phi (the line of centres at contact; NaN when the white misses it)."""
    dx = math.cos(phi)
    dy = math.sin(phi)
    rx = px - wx
    ry = py - wy
    along = rx * dx + ry * dy
    b = rx * dy - ry * dx
    h = 4.0 * R * R - b * b
    if h <= 0.0 or along <= 0.0:
        return np.nan
    s = along - math.sqrt(h)
    cx = wx + s * dx
    cy = wy + s * dy
    return math.atan2(py - cy, px - cx)


@njit(cache=True, inline="always")
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _clear(j, aim, L2, wx, wy, gx, gy, reds, on, block2):
    """The white's path to the ghost ball and the red's to the pocket entry
    touch no other ball (the white's place counts for the red's path)."""
    n = reds.shape[0]
    px = reds[j, 0]
    py = reds[j, 1]
    fx = px + L2 * math.cos(aim)
    fy = py + L2 * math.sin(aim)
    for m in range(n):
        if m == j or not on[m]:
            continue
        qx = reds[m, 0]
        qy = reds[m, 1]
        if _point_segment2(qx, qy, wx, wy, gx, gy) < block2:
            return False
        if _point_segment2(qx, qy, px, py, fx, fy) < block2:
            return False
    return _point_segment2(wx, wy, px, py, fx, fy) >= block2


@njit(cache=True)
def shot_table(white, reds, on, win, R, width, length, sigma_phi, sigma_model, min_cos_cut, clearance, out,
               blockers=True):
    """Fill ``out`` (n, 6, N_COLS) with every direct shot's columns (``C_*``);
    C_PROB is 0 for an impossible shot, and (with ``blockers``) for a blocked one."""
    n = reds.shape[0]
    wx = white[0]
    wy = white[1]
    block = 2.0 * R + clearance
    block2 = block * block
    for j in range(n):
        for k in range(win.shape[1]):
            o = out[j, k]
            for c in range(N_COLS):
                o[c] = 0.0
            if not on[j]:
                continue
            lo = win[j, k, 0]
            hi = win[j, k, 1]
            if not (hi >= lo):  # NaN: no window
                continue
            px = reds[j, 0]
            py = reds[j, 1]
            aim = 0.5 * (lo + hi)
            half = 0.5 * (hi - lo)
            ex = math.cos(aim)
            ey = math.sin(aim)
            gx = px - 2.0 * R * ex
            gy = py - 2.0 * R * ey
            o[C_AIM] = aim
            o[C_HALF] = half
            o[C_L2] = win[j, k, 2]
            # the ghost ball must lie on the cloth
            if gx < R - 1e-6 or gx > width - R + 1e-6 or gy < R - 1e-6 or gy > length - R + 1e-6:
                continue
            vx = gx - wx
            vy = gy - wy
            L1 = math.sqrt(vx * vx + vy * vy)
            if L1 < 1e-9:
                continue
            cosc = (vx * ex + vy * ey) / L1
            o[C_L1] = L1
            o[C_COSCUT] = cosc
            phi = math.atan2(vy, vx)
            o[C_PHI] = phi
            if cosc < min_cos_cut:
                continue
            # gain d(red direction)/d(cue angle), from the contact geometry
            dphi = 1e-5
            t1 = _red_direction(wx, wy, phi + dphi, px, py, R)
            t0 = _red_direction(wx, wy, phi - dphi, px, py, R)
            if not (t1 == t1 and t0 == t0):
                continue
            g = _wrap(t1 - t0) / (2.0 * dphi)
            o[C_GAIN] = g
            if blockers:
                if not _clear(j, aim, o[C_L2], wx, wy, gx, gy, reds, on, block2):
                    continue
                o[C_CLEAR] = 1.0
            sig = math.sqrt((g * sigma_phi) ** 2 + sigma_model * sigma_model)
            o[C_PROB] = math.erf(half / (sig * math.sqrt(2.0)))


@njit(cache=True)
def best_prob(white, reds, on, win, R, width, length, sigma_phi, sigma_model, min_cos_cut, clearance, tab):
    """The best direct shot's P (``shot_table`` with blockers), checking the
    paths of the shots in order of their unblocked P only until one is clear."""
    shot_table(white, reds, on, win, R, width, length, sigma_phi, sigma_model, min_cos_cut, clearance, tab, False)
    n = reds.shape[0]
    K = win.shape[1]
    flat = np.empty(n * K)
    for j in range(n):
        for k in range(K):
            flat[j * K + k] = tab[j, k, C_PROB]
    order = np.argsort(-flat)
    block = 2.0 * R + clearance
    block2 = block * block
    for q in range(order.size):
        i = order[q]
        p = flat[i]
        if p <= 0.0:
            return 0.0
        j = i // K
        k = i % K
        o = tab[j, k]
        gx = reds[j, 0] - 2.0 * R * math.cos(o[C_AIM])
        gy = reds[j, 1] - 2.0 * R * math.sin(o[C_AIM])
        if _clear(j, o[C_AIM], o[C_L2], white[0], white[1], gx, gy, reds, on, block2):
            return p
    return 0.0


GRID_STEP = 0.01  # m, cell of the window lookup grid for the position values


@njit(cache=True, parallel=True)
def window_grid(width, length, step, pockets, plines, npl, pcirc, npc, R):
    """Windows from every point of a grid over the cloth (step m, from x = 0,
    y = 0) into every pocket: (6, nx, ny, 3) rows (lo - thc, hi - thc, entry),
    angles relative to the direction of the pocket centre; NaN where none."""
    nx = int(width / step) + 2
    ny = int(length / step) + 2
    K = pockets.shape[0]
    out = np.empty((K, nx, ny, 3))
    for c in prange(nx * ny):
        ix = c // ny
        iy = c % ny
        x = min(max(ix * step, R), width - R)
        y = min(max(iy * step, R), length - R)
        for k in range(K):
            lo, hi, t = window_one(x, y, k, pockets, plines, npl, pcirc, npc, R, N_SAMPLES, N_BISECT)
            thc = math.atan2(pockets[k, 1] - y, pockets[k, 0] - x)
            out[k, ix, iy, 0] = lo - thc
            out[k, ix, iy, 1] = hi - thc
            out[k, ix, iy, 2] = t
    return out


@njit(cache=True)
def window_lookup(grid, step, pockets, k, x, y):
    """(lo, hi, entry) into pocket k from (x, y), interpolated in ``grid``
    (bilinear where the four cells have a window, else the nearest cell)."""
    nx = grid.shape[1]
    ny = grid.shape[2]
    fx = min(max(x / step, 0.0), nx - 1.000001)
    fy = min(max(y / step, 0.0), ny - 1.000001)
    ix = int(fx)
    iy = int(fy)
    ax = fx - ix
    ay = fy - iy
    thc = math.atan2(pockets[k, 1] - y, pockets[k, 0] - x)
    ok = True
    for dx in range(2):
        for dy in range(2):
            if not (grid[k, ix + dx, iy + dy, 1] >= grid[k, ix + dx, iy + dy, 0]):
                ok = False
    if ok:
        v = np.empty(3)
        for c in range(3):
            v[c] = ((1 - ax) * (1 - ay) * grid[k, ix, iy, c] + ax * (1 - ay) * grid[k, ix + 1, iy, c]
                    + (1 - ax) * ay * grid[k, ix, iy + 1, c] + ax * ay * grid[k, ix + 1, iy + 1, c])
        return v[0] + thc, v[1] + thc, v[2]
    jx = ix + (1 if ax > 0.5 else 0)
    jy = iy + (1 if ay > 0.5 else 0)
    lo = grid[k, jx, jy, 0]
    hi = grid[k, jx, jy, 1]
    if not (hi >= lo):
        return np.nan, np.nan, 0.0
    return lo + thc, hi + thc, grid[k, jx, jy, 2]


@njit(cache=True)
def row_windows(win, reds, on, base_reds, base_win, grid, step, pockets):
    """Fill ``win`` (n, K, 3) with the pocket windows of one position (reds
    (n, 2), on (n,)) of a table whose own balls were ``base_reds`` with
    windows ``base_win``: a ball off the table none (nan, nan, 0), one that
    has not moved its table's, a moved one the lookup ``grid``'s. Returns how
    many balls are on."""
    n, K = win.shape[0], win.shape[1]
    count = 0
    for j in range(n):
        if not on[j]:
            for k in range(K):
                win[j, k, 0] = np.nan
                win[j, k, 1] = np.nan
                win[j, k, 2] = 0.0
            continue
        count += 1
        dx = reds[j, 0] - base_reds[j, 0]
        dy = reds[j, 1] - base_reds[j, 1]
        if dx * dx + dy * dy < 1e-14:
            for k in range(K):
                for c in range(3):
                    win[j, k, c] = base_win[j, k, c]
        else:
            for k in range(K):
                lo, hi, e = window_lookup(grid, step, pockets, k, reds[j, 0], reds[j, 1])
                win[j, k, 0] = lo
                win[j, k, 1] = hi
                win[j, k, 2] = e
    return count


@njit(cache=True, parallel=True)
def position_values(whites, reds, on, row_table, base_reds, base_win, grid, step, pockets, R, width, length,
                    sigma_phi, sigma_model, min_cos_cut, clearance):
    """(S,) best direct-shot P from each of S tables (whites (S, 2), reds
    (S, n, 2), on (S, n)); 1 where no red is left. Row s belongs to table
    ``row_table[s]``: a red that has not moved from ``base_reds[t]`` keeps its
    window from ``base_win[t]``; the others' come from the lookup ``grid``."""
    S = whites.shape[0]
    n = base_reds.shape[1]
    K = pockets.shape[0]
    out = np.zeros(S)
    for s in prange(S):
        t = row_table[s]
        win = np.empty((n, K, 3))
        if row_windows(win, reds[s], on[s], base_reds[t], base_win[t], grid, step, pockets) == 0:
            out[s] = 1.0
            continue
        tab = np.empty((n, K, N_COLS))
        out[s] = best_prob(whites[s], reds[s], on[s], win, R, width, length, sigma_phi, sigma_model, min_cos_cut,
                           clearance, tab)
    return out


@njit(cache=True)
def erf_array(x):
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = math.erf(x[i])
    return out
