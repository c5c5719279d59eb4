"""``PlannerConfig``: every knob of the planner, typed, with a default and a help line.

The fields are flat and of simple types (float, int, bool, str) so that a
player spec such as ``planner:rank=2,spin=true,noise_samples=16`` maps onto
them key by key (:meth:`PlannerConfig.from_mapping` converts strings).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

__all__ = ["PlannerConfig"]


def _f(default, help: str):
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class PlannerConfig:
    rank: float = _f(1.0, "execution noise magnitude in tournament units (0: noiseless); the planner plans "
                          "under this noise and is played with it")
    max_speed: float = _f(6.0, "cue speed (m/s) at power 1, the game's max_speed")
    table: str = _f("pool-7ft", "table name (pool-7ft, pool-9ft, snooker-12ft)")
    teacher: bool = _f(False, "cheap mode for training targets: geometry and one refinement pass, no "
                              "full-table simulation, no noise samples")
    spin: bool = _f(False, "also choose cue elevation and tip offsets (theta, a, b) for position play; the "
                           "shot then needs the full strike (plan()/execute(), not the env's vector action)")
    tip_noise: bool = _f(False, "plan (and execute()) with the tournament noise on theta, a and b as well as "
                                "on power and angle (always on with spin)")
    candidates: int = _f(16, "pots per table refined by simulation (the best by the geometric estimate)")
    powers: int = _f(7, "cue speeds tried per pot")
    refine_iters: int = _f(2, "secant steps correcting the cue angle for throw (open-table simulation)")
    window_steps: int = _f(5, "bisection steps per edge of a pot's simulated acceptance window")
    finalists: int = _f(8, "shots per table re-scored over noise samples")
    noise_samples: int = _f(8, "noise samples per finalist in the first round (antithetic pairs)")
    noise_rounds: int = _f(3, "rounds of successive halving: each keeps the better half of the finalists "
                              "and plays them twice as many more times")
    prior_weight: float = _f(3.0, "weight, in samples, of the estimate from geometry and the nominal "
                                  "simulation when it is blended with the noise samples' mean")
    position_weight: float = _f(0.6, "weight of the position: the next shot's estimated success from where "
                                     "the white stops, in units of one red (10 points)")
    white_penalty: float = _f(20.0, "points taken off a simulated outcome that pots the white, on top of "
                                   "the game's -8")
    rank_floor: float = _f(0.5, "smallest noise rank the geometric success estimate assumes (keeps it "
                                "discriminating at rank 0)")
    model_sigma_deg: float = _f(0.3, "spread (deg) of the red's direction added to the estimate for what "
                                     "the geometry leaves out")
    max_cut_deg: float = _f(80.0, "largest cut angle tried (deg)")
    min_prob: float = _f(0.02, "smallest geometric success estimate for a pot to be refined")
    clearance: float = _f(0.002, "extra margin (m) beyond 2R for a path to count as clear")
    window_radius_scale: float = _f(0.8, "ball radius scale for the geometric pocket windows (the physics "
                                         "pots some balls that graze a jaw)")
    min_speed: float = _f(0.4, "smallest cue speed tried (m/s)")
    max_shot_speed: float = _f(5.5, "largest cue speed of the usual power grid (m/s)")
    safety_threshold: float = _f(0.35, "when no pot's estimate reaches this, safety shots (hit a red, the "
                                       "white's position scored as ever) join the candidates")
    safeties: int = _f(4, "reds per table tried as safety shots")
    break_reds: int = _f(10, "with this many reds or more on the table, safety shots are also tried hard "
                             "(a break, opening a cluster)")
    break_speed: float = _f(4.5, "cue speed (m/s) of those hard safety shots")
    kick_threshold: float = _f(0.15, "when no pot's estimate reaches this, one-cushion banks and kicks join")
    kicks: int = _f(4, "bank and kick shots per table")
    spin_tip: float = _f(0.4, "tip offset (ball radii) of the follow, draw and side options (spin)")
    spin_theta: float = _f(8.0, "cue elevation (deg) of the elevated options (spin)")
    spin_shots: int = _f(8, "best centre-ball shots per table expanded into the spin options (spin)")
    spin_speeds: int = _f(3, "cue speeds per spin option: the centre-ball shot's, or that many from 0.7 to 1.4 "
                             "times it (spin)")

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "bool" or isinstance(f.default, bool):
                if not isinstance(v, bool):
                    raise ValueError(f"planner setting {f.name} must be true or false, got {v!r}")
            elif isinstance(f.default, int):
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ValueError(f"planner setting {f.name} must be a whole number, got {v!r}")
            elif isinstance(f.default, float):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ValueError(f"planner setting {f.name} must be a finite number, got {v!r}")
            elif isinstance(f.default, str) and not isinstance(v, str):
                raise ValueError(f"planner setting {f.name} must be a string, got {v!r}")
        nonneg = ("rank", "prior_weight", "position_weight", "white_penalty", "rank_floor", "model_sigma_deg",
                  "min_prob", "clearance", "break_speed", "safety_threshold", "kick_threshold", "spin_tip", "spin_theta")
        for name in nonneg:
            if getattr(self, name) < 0:
                raise ValueError(f"planner setting {name} must be a finite number >= 0, got {getattr(self, name)!r}")
        for name in ("candidates", "powers", "finalists", "noise_samples", "noise_rounds"):
            if getattr(self, name) < 1:
                raise ValueError(f"planner setting {name} must be a whole number >= 1, got {getattr(self, name)!r}")
        if self.spin_speeds < 1:
            raise ValueError(f"planner setting spin_speeds must be a whole number >= 1, got {self.spin_speeds!r}")
        if not self.break_speed <= self.max_speed:
            raise ValueError(f"planner setting break_speed must not exceed max_speed, got {self.break_speed!r}")
        for name in ("refine_iters", "window_steps", "safeties", "kicks", "spin_shots", "break_reds"):
            if getattr(self, name) < 0:
                raise ValueError(f"planner setting {name} must be a whole number >= 0, got {getattr(self, name)!r}")
        if self.max_speed <= 0:
            raise ValueError(f"planner setting max_speed must be a positive number of m/s, got {self.max_speed!r}")
        if not 0 < self.min_speed < self.max_shot_speed <= self.max_speed:
            raise ValueError("planner settings need 0 < min_speed < max_shot_speed <= max_speed (m/s)")
        if not 0 < self.max_cut_deg < 90:
            raise ValueError(f"planner setting max_cut_deg must lie in (0, 90) degrees, got {self.max_cut_deg!r}")
        if not 0 < self.window_radius_scale <= 1:
            raise ValueError("planner setting window_radius_scale must lie in (0, 1], "
                             f"got {self.window_radius_scale!r}")
        if self.spin_tip >= 0.9:
            raise ValueError(f"planner setting spin_tip must be below 0.9 ball radii (a miscue), got {self.spin_tip!r}")
        if self.spin_theta >= 60:
            raise ValueError(f"planner setting spin_theta must be below 60 degrees, got {self.spin_theta!r}")
        from ...physics.table import TABLE_NAMES

        if self.table not in TABLE_NAMES:
            raise ValueError(f"planner setting table must be one of {', '.join(TABLE_NAMES)}, got {self.table!r}")

    # ------------------------------------------------------------------ specs

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def help(cls) -> dict[str, str]:
        """Setting name -> its one-line help."""
        return {f.name: f.metadata["help"] for f in fields(cls)}

    @classmethod
    def from_mapping(cls, values: dict) -> "PlannerConfig":
        """A config from ``{key: value}``; values may be strings (as in a spec
        ``planner:rank=2,spin=true``), converted to the field's type. ValueError
        (one sentence) for an unknown key or a value of the wrong kind."""
        known = {f.name: f for f in fields(cls)}
        kw = {}
        for key, raw in values.items():
            if key not in known:
                raise ValueError(f"unknown planner setting {key!r}; known: {', '.join(known)}")
            f = known[key]
            kw[key] = _convert(key, raw, f.default)
        return cls(**kw)

    def to_dict(self) -> dict:
        return asdict(self)


def _convert(key, raw, default):
    if not isinstance(raw, str):
        if isinstance(default, float) and isinstance(raw, int) and not isinstance(raw, bool):
            return float(raw)
        return raw
    s = raw.strip()
    if isinstance(default, bool):
        low = s.lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"planner setting {key} must be true or false, got {raw!r}")
    if isinstance(default, int):
        try:
            return int(s)
        except ValueError:
            raise ValueError(f"planner setting {key} must be a whole number, got {raw!r}") from None
    if isinstance(default, float):
        try:
            return float(s)
        except ValueError:
            raise ValueError(f"planner setting {key} must be a finite number, got {raw!r}") from None
    return s

