"""Execution noise: the one model of how a player's intended shot is played.

The computer-pool tournament model (ICGA Computer Olympiad, FastFiz): each of
the five strike parameters is played with independent Gaussian noise,

======================  ==================  =========================
parameter               sigma per rank      here
======================  ==================  =========================
phi (cue angle)         0.125 deg           ``SIGMA_PHI`` (rad)
theta (cue elevation)   0.1 deg             ``SIGMA_THETA_DEG`` (deg)
V (cue speed)           0.075 m/s           ``SIGMA_V`` (m/s)
a, b (tip offsets)      0.5 mm              ``SIGMA_TIP`` (ball radii)
======================  ==================  =========================

and one magnitude, the rank, multiplies all five (rank 0: noiseless; the
2011 tournament's "low" noise is 1, "high" 5). Shots are written as the game
takes them: ``power = V0 / max_speed`` in [0, 1], ``angle`` in radians,
``theta`` in degrees, ``a`` and ``b`` in ball radii.

``ExecutionNoise(rank).perturb(rng, power, angle, theta, a, b)`` plays a
batch of intended shots; components left out (None) are not perturbed (a
centre-ball action of the env's ``vector`` encoding carries only power and
angle). Boundaries: power is folded back into [0, 1] by reflection and the
angle taken mod 2 pi (``played_power_angle``, for exploration too), theta reflected at 0
and clipped below 90 deg, and a tip offset pushed off the ball is pulled back
radially inside ``max_tip``.

Random numbers, one layout for every draw of shot noise (``standard_normals``):
``rng`` is either one ``numpy.random.Generator`` for the whole batch or a
sequence of Generators, one per row (table), so that a table's shots do not
depend on which tables share its batch (``agents.rng``). The (n, k) normals of
n shots (k: power, angle, then theta, a, b) are, from one Generator, one draw
of (k, n): every row's power normal, then every row's angle normal, ... (the
layout the recorded training runs drew); from one Generator per table, row
i's k normals in turn from table i's. Every player's rank is this noise, drawn
so: the expert's and the planner's shots are played through
``ExecutionNoise``, a network's exploration (``agents.network.exploration``)
adds its confidence term to the same spreads and moves the shot with the same
``played_power_angle``, and the planner's and the taught player's lookahead
read its spreads. The planner's own outcome estimate draws a different thing
with it, N samples of each shot in antithetic pairs (``antithetic_normals``:
each table's rows from its generator, (rows, N/2, k) at a time).

(Before issue 18, ``ExecutionNoise`` drew (n, k) from one Generator, row by
row. What that changes is the draws of several tables sharing one Generator
with a rule player, e.g. a player node serving the expert on several tables;
evaluations, matches and the ladder give each table its own Generator, and
training's exploration always drew (k, n), so the recorded runs, the shipped
ladder's figures and the shipped taught player play as before.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics import BallParams
from .rng import RngLike, check_rng, generator_for, normal_rows  # (check_rng, generator_for: re-exported)

__all__ = ["SIGMA_PHI", "SIGMA_PHI_DEG", "SIGMA_THETA_DEG", "SIGMA_V", "SIGMA_TIP_M", "SIGMA_TIP",
           "ExecutionNoise", "standard_normals", "antithetic_normals", "played_power_angle", "reflect01",
           "generator_for", "check_rng", "RngLike"]

SIGMA_PHI_DEG = 0.125                   # deg, cue angle, per rank unit
SIGMA_PHI = math.radians(SIGMA_PHI_DEG)  # the same in radians
SIGMA_THETA_DEG = 0.1                   # deg, cue elevation, per rank unit
SIGMA_V = 0.075                         # m/s, cue speed, per rank unit
SIGMA_TIP_M = 0.0005                    # m, tip offsets a and b, per rank unit
SIGMA_TIP = SIGMA_TIP_M / BallParams().R  # ball radii (0.0175)


def reflect01(x: np.ndarray) -> np.ndarray:
    """Fold values into [0, 1] by reflection at 0 and 1."""
    y = np.mod(np.asarray(x, dtype=np.float64), 2.0)
    return np.where(y > 1.0, 2.0 - y, y)


def standard_normals(rng: RngLike, n: int, k: int) -> np.ndarray:
    """(n, k) standard normals for n shots, k per shot: the one layout (module docstring), one
    Generator drawing (k, n) at once, one Generator per table drawing its row."""
    return normal_rows(rng, k, n).T


def antithetic_normals(rng: RngLike, tab: np.ndarray, N: int, k: int) -> np.ndarray:
    """(n, N, k) standard normals for n rows (their tables ``tab``) each played N times, in antithetic
    pairs (z, -z): the rows of table t from ``generator_for(rng, t)``, (rows, ceil(N/2), k) at once."""
    z = np.empty((tab.shape[0], N, k))
    half = (N + 1) // 2
    for t in np.unique(tab):
        idx = np.flatnonzero(tab == t)
        zz = generator_for(rng, int(t)).standard_normal((idx.size, half, k))
        z[idx] = np.concatenate([zz, -zz], axis=1)[:, :N]
    return z


def played_power_angle(power, angle, sigma_power, sigma_angle, z: np.ndarray):
    """The power and angle (rad) played for normals ``z`` (n, >= 2): power + sigma_power z[:, 0] folded
    back into [0, 1], angle + sigma_angle z[:, 1] mod 2 pi (the sigmas: numbers or one per row)."""
    return reflect01(power + sigma_power * z[:, 0]), np.mod(angle + sigma_angle * z[:, 1], 2.0 * math.pi)


@dataclass(frozen=True)
class ExecutionNoise:
    """Tournament execution noise of magnitude ``rank`` (see the module docstring).

    max_speed: cue speed (m/s) at power 1, which turns sigma_V into a power
    spread. max_tip: the largest tip offset sqrt(a^2 + b^2) a noisy strike may
    reach (ball radii; the physics refuses 1).
    """

    rank: float = 1.0
    max_speed: float = 6.0
    max_tip: float = 0.95
    max_theta: float = 89.0

    def __post_init__(self) -> None:
        if not (isinstance(self.rank, (int, float)) and math.isfinite(self.rank) and self.rank >= 0):
            raise ValueError(f"noise rank must be a finite number >= 0, got {self.rank!r}")
        if not (math.isfinite(self.max_speed) and self.max_speed > 0):
            raise ValueError(f"max_speed must be a positive number of m/s, got {self.max_speed!r}")
        if not 0.0 < self.max_tip < 1.0:
            raise ValueError(f"max_tip must lie in (0, 1) ball radii, got {self.max_tip!r}")

    # the spreads at this rank
    @property
    def sigma_power(self) -> float:
        return self.rank * SIGMA_V / self.max_speed

    @property
    def sigma_angle(self) -> float:
        """rad"""
        return self.rank * SIGMA_PHI

    @property
    def sigma_theta(self) -> float:
        """deg"""
        return self.rank * SIGMA_THETA_DEG

    @property
    def sigma_tip(self) -> float:
        """ball radii"""
        return self.rank * SIGMA_TIP

    def sigmas(self) -> dict[str, float]:
        return {"power": self.sigma_power, "angle": self.sigma_angle, "theta": self.sigma_theta,
                "a": self.sigma_tip, "b": self.sigma_tip}

    def apply(self, z: np.ndarray, power, angle, theta=None, a=None, b=None):
        """The shots perturbed by given standard normals ``z`` (n, k): columns
        power, angle, then theta, a, b when given (k = 2 or 5). Returns the
        tuple (power, angle, theta, a, b), None where not given."""
        p = np.asarray(power, dtype=np.float64).reshape(-1)
        ang = np.asarray(angle, dtype=np.float64).reshape(-1)
        z = np.asarray(z, dtype=np.float64).reshape(p.shape[0], -1)
        p2, a2 = played_power_angle(p, ang, self.sigma_power, self.sigma_angle, z)
        spin = theta is not None or a is not None or b is not None
        if not spin:
            return p2, a2, None, None, None
        if z.shape[1] < 5:
            raise ValueError("perturbing theta, a and b needs five normals per shot")
        n = p.shape[0]
        th = np.zeros(n) if theta is None else np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,))
        ta = np.zeros(n) if a is None else np.broadcast_to(np.asarray(a, dtype=np.float64), (n,))
        tb = np.zeros(n) if b is None else np.broadcast_to(np.asarray(b, dtype=np.float64), (n,))
        th2 = np.minimum(np.abs(th + self.sigma_theta * z[:, 2]), self.max_theta)
        ta2 = ta + self.sigma_tip * z[:, 3]
        tb2 = tb + self.sigma_tip * z[:, 4]
        r = np.hypot(ta2, tb2)
        scale = np.where(r > self.max_tip, self.max_tip / np.maximum(r, 1e-300), 1.0)
        return p2, a2, th2, ta2 * scale, tb2 * scale

    def perturb(self, rng: RngLike, power, angle, theta=None, a=None, b=None):
        """Play the intended shots (B,) with this noise: returns (power, angle,
        theta, a, b), each perturbed when given and None when left out. Row i
        has 2 normals, or 5 with any of theta, a, b (``standard_normals``)."""
        p = np.asarray(power, dtype=np.float64).reshape(-1)
        k = 5 if (theta is not None or a is not None or b is not None) else 2
        z = standard_normals(rng, p.shape[0], k)
        return self.apply(z, p, angle, theta, a, b)
