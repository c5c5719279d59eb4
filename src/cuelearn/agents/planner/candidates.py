"""Shots besides the direct pots: safeties (hit a red, the position scored as
ever) when no pot looks likely, one-rail banks (the red off a rail) and kicks
(the white off a rail) when even less does, and a fallback for a table with
nothing else. Mixed into ``Planner``."""

from __future__ import annotations

import math

import numpy as np

from .shots import KIND_BANK, KIND_FALLBACK, KIND_KICK, KIND_SAFETY, Rows, clear_path

__all__ = ["CandidateShots"]


class CandidateShots:
    """Safety, bank, kick and fallback rows (needs ``self.R``, ``self.cfg``, ``self.model``)."""

    def safeties(self, base, tables):
        """Safety rows for ``tables``: the white sent at a red it can reach
        straight, full ball and half ball either side, at two speeds, and with
        ``break_reds`` or more reds on the table (a rack, a cluster) also hard
        (``break_speed``), to open the reds up."""
        pos, _, _, on = base
        R = self.R
        parts = []
        for t in tables:
            w = pos[t, 0]
            idx = np.flatnonzero(on[t])
            if idx.size == 0:
                continue
            reds = pos[t, 1 + idx]
            d = np.hypot(reds[:, 0] - w[0], reds[:, 1] - w[1])
            good = []
            for jj in np.argsort(d):
                j = idx[jj]
                u = (pos[t, 1 + j] - w) / max(d[jj], 1e-9)
                contact = pos[t, 1 + j] - 2 * R * u
                others = np.delete(reds, jj, axis=0)
                if others.size:
                    seg = contact - w
                    L2 = float(seg @ seg)
                    s = np.clip(((others - w) @ seg) / max(L2, 1e-12), 0, 1)
                    dist = np.hypot(*(others - (w + s[:, None] * seg)).T)
                    if np.any(dist < 2 * R + self.cfg.clearance):
                        continue
                good.append((j, math.atan2(u[1], u[0]), float(d[jj])))
                if len(good) >= self.cfg.safeties:
                    break
            speeds = (0.8, 1.6) + ((self.cfg.break_speed,) if idx.size >= self.cfg.break_reds else ())
            for j, phi, dd in good:
                half = math.asin(min(1.0, R / max(dd, 2 * R)))  # a half-ball hit
                for off in (0.0, -half, half):
                    for V in speeds:
                        parts.append((t, j, phi + off, V, dd))
        if not parts:
            return Rows.concat([])
        a = np.array(parts)
        n = a.shape[0]
        return Rows(tab=a[:, 0].astype(np.int64), kind=np.full(n, KIND_SAFETY), red=a[:, 1].astype(np.int64),
                    pocket=np.full(n, -1), phi=a[:, 2], V0=a[:, 3], L1=a[:, 4])

    def banks(self, base, tables):
        """One-rail banks: the red sent at its pocket's mirror image in a rail
        line (the line its centre bounces on), the bounce point on the rail
        away from the pockets, the white's and the red's paths clear; the
        cheapest ``kicks`` per table by path length and cut."""
        pos, _, _, on = base
        R = self.R
        m = self.model
        W, L = m.table.width, m.table.length
        pockets = m.table.pockets
        rows = []
        for t in tables:
            w = pos[t, 0]
            cands = []
            reds_on = np.flatnonzero(on[t])
            for j in reds_on:
                p = pos[t, 1 + j]
                others = pos[t, 1 + reds_on[reds_on != j]]
                for k in range(pockets.shape[0]):
                    q = pockets[k, :2]
                    for (nx, ny, c) in m.rails:
                        n = np.array([nx, ny])
                        dp = float(n @ p - c)
                        dq = float(n @ q - c)
                        if dp * dq <= 0 or abs(dq) < 0.1:
                            continue  # the pocket is on that rail, or behind it
                        qm = q - 2 * dq * n
                        # bounce point on the rail line
                        s_ = dp / (dp - float(n @ qm - c))
                        bp = p + s_ * (qm - p)
                        along = bp[1] if nx == 1.0 else bp[0]
                        span = L if nx == 1.0 else W
                        if along < 0.12 or along > span - 0.12 or abs(along - span / 2) < 0.1:
                            continue
                        aim = math.atan2(qm[1] - p[1], qm[0] - p[0])
                        g = p - 2 * R * np.array([math.cos(aim), math.sin(aim)])
                        vw = g - w
                        L1 = math.hypot(*vw)
                        if L1 < 1e-6:
                            continue
                        cosc = (vw[0] * math.cos(aim) + vw[1] * math.sin(aim)) / L1
                        if cosc < 0.6:
                            continue
                        if not (clear_path(w, g, others, 2 * R + self.cfg.clearance)
                                and clear_path(p, bp, others, 2 * R + self.cfg.clearance)
                                and clear_path(bp, q, others, 2 * R + self.cfg.clearance)):
                            continue
                        L2 = math.hypot(*(qm - p))
                        cands.append(((L1 + 2 * L2) / cosc, j, k, aim, L1, L2, cosc))
            cands.sort(key=lambda c: c[0])
            for _, j, k, aim, L1, L2, cosc in cands[: self.cfg.kicks]:
                rows.append((t, j, k, aim, L1, L2, cosc))
        if not rows:
            return Rows.concat([])
        a = np.array(rows)
        n = a.shape[0]
        return Rows(tab=a[:, 0].astype(np.int64), kind=np.full(n, KIND_BANK), red=a[:, 1].astype(np.int64),
                    pocket=a[:, 2].astype(np.int64), aim=a[:, 3], half=np.full(n, 0.02), L1=a[:, 4],
                    L2=a[:, 5], coscut=a[:, 6], prob=np.full(n, 0.0))

    def bank_offsets(self, rows):
        """Each refined bank also aimed 1 and 2 degrees either side (in the
        red's direction, through the gain): the rebound is not a mirror."""
        offs = np.radians([-2.0, -1.0, 0.0, 1.0, 2.0])
        idx = np.repeat(np.arange(len(rows)), offs.size)
        out = rows.take(idx)
        d = np.tile(offs, len(rows))
        g = np.where(np.abs(out.gain) > 1e-6, out.gain, -1.0)
        out.phi = out.phi + d / g
        return out

    def kicks(self, base, tables):
        """One-rail kicks for a white that reaches no red straight: the white
        sent at the mirror image of a red's centre in a rail line (the red is
        hit, near full), on a small grid of cue angles and two speeds."""
        pos, _, _, on = base
        R = self.R
        m = self.model
        W, L = m.table.width, m.table.length
        parts = []
        for t in tables:
            w = pos[t, 0]
            reds_on = np.flatnonzero(on[t])
            cands = []
            for j in reds_on:
                p = pos[t, 1 + j]
                others = pos[t, 1 + reds_on[reds_on != j]]
                for (nx, ny, c) in m.rails:
                    n = np.array([nx, ny])
                    dp = float(n @ p - c)
                    dw = float(n @ w - c)
                    pm = p - 2 * dp * n
                    s_ = dw / (dw - float(n @ pm - c))
                    bp = w + s_ * (pm - w)
                    along = bp[1] if nx == 1.0 else bp[0]
                    span = L if nx == 1.0 else W
                    if along < 0.12 or along > span - 0.12 or abs(along - span / 2) < 0.1:
                        continue
                    if not (clear_path(w, bp, others, 2 * R) and clear_path(bp, p, others, 2 * R)):
                        continue
                    cands.append((math.hypot(*(pm - w)), j, math.atan2(pm[1] - w[1], pm[0] - w[0])))
            cands.sort(key=lambda c: c[0])
            for dist, j, phi in cands[: self.cfg.kicks]:
                for off in np.radians([-0.6, -0.3, 0.0, 0.3, 0.6]):
                    for V in (1.2, 2.2):
                        parts.append((t, j, phi + off, V, dist))
        if not parts:
            return Rows.concat([])
        a = np.array(parts)
        n = a.shape[0]
        return Rows(tab=a[:, 0].astype(np.int64), kind=np.full(n, KIND_KICK), red=a[:, 1].astype(np.int64),
                    pocket=np.full(n, -1), phi=a[:, 2], V0=a[:, 3], L1=a[:, 4])

    def _fallback(self, base, tables):
        """The nearest red, full ball, at a medium speed (any table without a
        candidate; the white then meets a ball, a red in this game)."""
        pos, _, _, on = base
        parts = []
        for t in tables:
            idx = np.flatnonzero(on[t])
            w = pos[t, 0]
            if idx.size == 0:
                parts.append((t, -1, math.pi / 2, self.cfg.min_speed))
                continue
            d = np.hypot(*(pos[t, 1 + idx] - w).T)
            j = idx[int(np.argmin(d))]
            v = pos[t, 1 + j] - w
            parts.append((t, j, math.atan2(v[1], v[0]), 1.5))
        a = np.array(parts)
        n = a.shape[0]
        return Rows(tab=a[:, 0].astype(np.int64), kind=np.full(n, KIND_FALLBACK), red=a[:, 1].astype(np.int64),
                    pocket=np.full(n, -1), phi=a[:, 2], V0=a[:, 3])
