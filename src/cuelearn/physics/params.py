"""Ball and cue parameters, with pooltool 0.6.0's defaults for pool balls.

All values SI: kg, m, s. Friction coefficients are dimensionless except the
spinning coefficient ``u_sp``, which pooltool defines as
``u_sp_proportionality * R`` (so that spin decays in the same time for any R).
The compiled engine reads them from one packed float64 vector (``P_*``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

# Indices into the packed parameter vector the compiled engine reads.
(P_M, P_R, P_U_S, P_U_R, P_U_SP, P_G, P_E_B, P_E_C, P_F_C, P_CUSHION_H, P_CUE_M, P_CUE_END_M,
 P_ENGLISH_THROTTLE, P_SQUIRT_THROTTLE) = range(14)
N_PARAMS = 14


def _check_finite_non_negative(obj, what: str) -> None:
    for f in fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not np.isfinite(v) or v < 0:
            raise ValueError(f"{what} parameter {f.name} must be a finite non-negative number, got {v!r}")


@dataclass(frozen=True)
class BallParams:
    """Physical parameters shared by every ball on a table.

    m: mass (kg); R: radius (m); u_s: sliding friction ball-cloth; u_r: rolling
    resistance; u_sp_proportionality: spinning friction per metre of radius
    (u_sp = u_sp_proportionality * R); e_b: ball-ball restitution; e_c, f_c:
    ball-cushion restitution and friction (Han 2005); g: gravity (m/s^2).
    Ball-ball friction is not a parameter: the frictional-inelastic model
    computes it from the contact's slip speed (Alciatore's fit).
    """

    m: float = 0.170097
    R: float = 0.028575
    u_s: float = 0.2
    u_r: float = 0.01
    u_sp_proportionality: float = 10 * 2 / 5 / 9
    e_b: float = 0.95
    e_c: float = 0.85
    f_c: float = 0.2
    g: float = 9.81

    @property
    def u_sp(self) -> float:
        """Spinning (z-spin) friction coefficient, dimensionless."""
        return self.u_sp_proportionality * self.R

    def __post_init__(self) -> None:
        _check_finite_non_negative(self, "ball")
        if self.R <= 0 or self.m <= 0:
            raise ValueError("ball radius and mass must be positive")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class CueParams:
    """Cue stick for the instantaneous-point strike (pooltool 0.6.0's defaults).

    M: cue mass (kg); end_mass: the effective end mass that sets squirt (kg);
    english_throttle scales the spin the strike gives (pooltool's
    ``InstantaneousPoint.english_throttle``: 0 none, 1 the model's);
    squirt_throttle scales the squirt angle (0 turns squirt off).
    """

    M: float = 0.567
    end_mass: float = 0.0056699
    english_throttle: float = 1.0
    squirt_throttle: float = 1.0

    def __post_init__(self) -> None:
        _check_finite_non_negative(self, "cue")
        if self.M <= 0 or self.end_mass <= 0:
            raise ValueError("cue mass and end mass must be positive")


def pack_params(ball: BallParams, cushion_height: float, cue: CueParams) -> np.ndarray:
    """The flat float64 vector the compiled engine reads (indices ``P_*``)."""
    p = np.empty(N_PARAMS, dtype=np.float64)
    p[P_M] = ball.m
    p[P_R] = ball.R
    p[P_U_S] = ball.u_s
    p[P_U_R] = ball.u_r
    p[P_U_SP] = ball.u_sp
    p[P_G] = ball.g
    p[P_E_B] = ball.e_b
    p[P_E_C] = ball.e_c
    p[P_F_C] = ball.f_c
    p[P_CUSHION_H] = cushion_height
    p[P_CUE_M] = cue.M
    p[P_CUE_END_M] = cue.end_mass
    p[P_ENGLISH_THROTTLE] = cue.english_throttle
    p[P_SQUIRT_THROTTLE] = cue.squirt_throttle
    return p
