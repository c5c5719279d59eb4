"""The table's mirror symmetries, applied to observations and actions.

A pool table is symmetric under the two mirrors through its centre lines:
``x -> width - x`` (across the table) and ``y -> length - y`` (along it);
the pockets, cushions and the physics are unchanged by either. The paper's
scores depend only on where the balls go, so a shot that scored in a state
scores the same, mirrored, in the mirrored state, and the expert (which aims
straight at a red through a path that is clear or not, a geometric test)
proposes the mirrored shot there. One training target is therefore four:
itself and its three mirrors (x, y, both). ``Reinforcement(symmetry=True)``
learns from all four.

Why: the network has to learn the geometry of aiming from few samples; the
mirrors give it four times as many at no simulation cost (measured in
docs/players.md).

The encodings (``observations``, ``actions``) mirror as follows:

* ``tuples`` (per red ``x_r, y_r, potted, x_w, y_w``, positions normalised to
  [0, 1]) and ``positions`` (per ball ``x, y, potted``): ``x -> 1 - x``,
  ``y -> 1 - y`` for the balls on the table; a potted ball keeps (0, 0).
* ``gray`` / ``gray-hwc`` / ``bgr`` top views: the image's rows run along ``x`` and its
  columns along ``y`` on a centred table, so the mirrors flip rows / columns.
* ``vector`` actions ``(power, o2, o3)``, ``angle = atan2(2 o3 - 1, 2 o2 - 1)``:
  ``o2 -> 1 - o2`` (x mirror), ``o3 -> 1 - o3`` (y mirror).
* ``angle`` actions ``(power, angle / 2pi)``: ``angle -> pi - angle`` (x),
  ``angle -> -angle`` (y), modulo 2 pi.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MIRRORS", "mirror_observations", "mirror_actions", "with_mirrors"]

# (flip_x, flip_y) of the identity and the three mirrors
MIRRORS: tuple[tuple[bool, bool], ...] = ((False, False), (True, False), (False, True), (True, True))


def mirror_observations(obs: np.ndarray, encoding: str, flip_x: bool, flip_y: bool) -> np.ndarray:
    """A batch of observations (B, ...) of ``encoding``, mirrored."""
    o = np.array(obs, copy=True)
    if encoding in ("tuples", "positions"):
        k = 5 if encoding == "tuples" else 3
        rows = o.reshape(o.shape[0], -1, k)
        on = rows[:, :, 2] == 0  # potted balls keep (0, 0)
        cols = []
        if flip_x:
            cols += [0, 3] if encoding == "tuples" else [0]
        if flip_y:
            cols += [1, 4] if encoding == "tuples" else [1]
        for c in cols:
            # the white's columns (3, 4 of a tuple) are on the table whenever a tuple is
            mask = on if c in (0, 1) else np.ones_like(on)
            rows[:, :, c] = np.where(mask, 1 - rows[:, :, c], rows[:, :, c])
        return rows.reshape(o.shape)
    if encoding in ("gray", "bgr", "gray-hwc"):
        if flip_x:
            o = o[:, ::-1]
        if flip_y:
            o = o[:, :, ::-1]
        return np.ascontiguousarray(o)
    raise ValueError(f"unknown observation encoding {encoding!r}")


def mirror_actions(actions: np.ndarray, encoding: str, flip_x: bool, flip_y: bool) -> np.ndarray:
    """A batch of actions (B, k) of ``encoding``, mirrored."""
    a = np.array(actions, dtype=np.float64, copy=True).reshape(len(actions), -1)
    if encoding == "vector":
        if flip_x:
            a[:, 1] = 1 - a[:, 1]
        if flip_y:
            a[:, 2] = 1 - a[:, 2]
        return a
    if encoding == "angle":
        ang = a[:, 1] * 2 * np.pi
        if flip_x:
            ang = np.pi - ang
        if flip_y:
            ang = -ang
        a[:, 1] = np.mod(ang, 2 * np.pi) / (2 * np.pi)
        return a
    raise ValueError(f"unknown action encoding {encoding!r}")


def with_mirrors(obs: np.ndarray, actions: np.ndarray, observation: str, action: str
                 ) -> tuple[np.ndarray, np.ndarray]:
    """One sample (obs of one state, its target action) and its three mirrors:
    (4, ...) observations and (4, k) actions, identity first."""
    o = np.asarray(obs)[None]
    t = np.asarray(actions, dtype=np.float64).reshape(1, -1)
    obs4 = np.concatenate([mirror_observations(o, observation, fx, fy) for fx, fy in MIRRORS])
    act4 = np.concatenate([mirror_actions(t, action, fx, fy) for fx, fy in MIRRORS])
    return obs4, act4
