"""Exploration (section 2.1.4): the shot played is drawn from a Gaussian about
the network's output, with a spread set by the player's rank and confidence.

The rule (also in docs/players.md)
----------------------------------
The network's output is read as a shot (power p in [0, 1], angle a in
radians). The shot played is::

    p' = reflect_[0,1](p + sigma_p * N(0, 1))
    a' = a + sigma_a * N(0, 1)                       (mod 2 pi)

    sigma_p = rank * SIGMA_V / max_speed + explore * (1 - c) * SIGMA_P_FULL
    sigma_a = rank * SIGMA_PHI           + explore * (1 - c) * SIGMA_A_FULL

(the rank terms are ``noise.ExecutionNoise(rank, max_speed)``'s spreads: the
one execution-noise model, read here, not derived again)

* ``rank`` is a fixed skill spread in units of the computer-pool tournament
  noise (ICGA / FastFiz: sigma_phi = 0.125 deg, sigma_V = 0.075 m/s; "low
  noise" = 1, "high noise" = 5). rank 0 is a noiseless player.
* ``c`` in [0, 1] is the player's confidence and ``explore`` (1 while
  training, 0 to play at the rank's spread only) switches the exploration term
  on. At c = 0 the Gaussian spans every shot: sigma_a = pi makes the angle
  nearly uniform on the circle and sigma_p = 0.5 (reflected at 0 and 1) covers
  the power range -- the paper's "at the first stage the rank of the network
  will allow the Gaussian output to vary over the whole range of
  possibilities". At c = 1 only the rank's spread is left.
* Confidence grows with success. After every shot, with s = 1 when the shot
  scored > 0 (the same test that makes a positive-reinforcement target) and
  0 otherwise::

      c <- clip(c + step * (s - target_success), 0, 1)

  i.e. +step*(1 - q) on a success and -step*q on a failure, q =
  ``target_success``. The mean drift is step*(P(success) - q), so c rises
  while the player, noise included, succeeds more often than q and falls
  when it succeeds less.

Why this rule: it is the success rule of evolution strategies (Rechenberg's
1/5 rule: widen the search when fewer than 1/5 of the trials succeed, narrow
it when more do), with q = 1/5 taken as is, not tuned. It gives what the
paper describes: a blank network starts with the widest spread and follows
its own output more as it succeeds ("with time, the neural network becomes
more confident of its abilities and starts to follow the generated hints");
a network that beats q even when played without noise drives c to 1 and
plays at its rank; and a player that keeps repeating a failing shot
(potting the white from its spot, section 3) loses confidence, so its spread
widens and the search pivots elsewhere. A rule that tracked the success
rate itself (c = moving average of s) would never let a player that
succeeds half the time narrow its spread below half the full range.

Why q = 1/5 and not 1/2: with 1/2 a random-level player's c stays near 0,
so its positive targets are random shots that happened to score; with 1/5
the network's own output soon is what gets played and refined (measured in
docs/players.md).

Defaults: step = 0.01, q = 0.2, c starts at 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..noise import ExecutionNoise, played_power_angle, reflect01, standard_normals

__all__ = ["Exploration", "SIGMA_P_FULL", "SIGMA_A_FULL", "reflect01"]

SIGMA_P_FULL = 0.5  # power spread at confidence 0 (power in [0, 1])
SIGMA_A_FULL = math.pi  # angle spread at confidence 0 (rad)


@dataclass
class Exploration:
    """Gaussian shot noise with a rank spread and a confidence-scaled exploration spread.

    rank: tournament-noise magnitudes (>= 0). explore: 1 while training, 0 for
    rank-only play. confidence: c in [0, 1]. step, target_success: the
    confidence rule above. max_speed: m/s at power 1 (turns sigma_V into a
    power spread).
    """

    rank: float = 0.0
    explore: float = 1.0
    confidence: float = 0.0
    step: float = 0.01
    target_success: float = 0.2
    max_speed: float = 6.0
    sigma_p_full: float = SIGMA_P_FULL
    sigma_a_full: float = SIGMA_A_FULL

    def __post_init__(self) -> None:
        for name in ("rank", "explore", "step", "max_speed", "sigma_p_full", "sigma_a_full"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"exploration {name} must be a finite number >= 0, got {v!r}")
        if not 0.0 <= self.confidence <= 1.0:
            raise ValueError(f"confidence must lie in [0, 1], got {self.confidence!r}")
        if not 0.0 < self.target_success < 1.0:
            raise ValueError(f"target success rate must lie in (0, 1), got {self.target_success!r}")
        if self.max_speed <= 0:
            raise ValueError("max_speed must be positive")

    def sigmas(self, confidence=None):
        """(sigma_power, sigma_angle in rad) at the current confidence, or at
        ``confidence`` (a number or an array, one per table)."""
        c = self.confidence if confidence is None else np.asarray(confidence, dtype=np.float64)
        free = self.explore * (1.0 - c)
        rank = ExecutionNoise(self.rank, self.max_speed)  # the rank's spreads: the one execution-noise model
        sp = rank.sigma_power + free * self.sigma_p_full
        sa = rank.sigma_angle + free * self.sigma_a_full
        return sp, sa

    def sample(self, power, angle, rng: np.random.Generator, confidence=None) -> tuple[np.ndarray, np.ndarray]:
        """Noisy shots about (B,) means: powers in [0, 1], angles in [0, 2pi).
        ``confidence``: per-table confidences (B,) instead of the player's one;
        ``rng``: one Generator or one per table, drawn as every execution noise is
        (``noise.standard_normals``)."""
        p = np.asarray(power, dtype=np.float64).reshape(-1)
        a = np.asarray(angle, dtype=np.float64).reshape(-1)
        sp, sa = self.sigmas(confidence)
        return played_power_angle(p, a, sp, sa, standard_normals(rng, p.shape[0], 2))

    def next_confidence(self, confidence, success):
        """The confidence rule applied to ``confidence`` (number or array) after
        shots that succeeded where ``success`` is true."""
        s = np.asarray(success, dtype=np.float64)
        return np.clip(np.asarray(confidence, dtype=np.float64) + self.step * (s - self.target_success), 0.0, 1.0)

    def update(self, success: bool) -> float:
        """Apply the confidence rule after one shot; returns the new confidence."""
        s = 1.0 if success else 0.0
        self.confidence = min(1.0, max(0.0, self.confidence + self.step * (s - self.target_success)))
        return self.confidence
