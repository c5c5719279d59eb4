"""Random draws for a batch of tables from one Generator or one per table.

A player's ``rng`` is either one ``numpy.random.Generator`` for the whole
batch (drawn from in table order, as a training run does) or a sequence of
Generators, one per table (evaluations and matches: each game's draws then
depend only on its own seed, whatever tables share its batch, so a game
played in another batch, process or machine plays the same).
"""

from __future__ import annotations

from typing import Sequence, Union

import numpy as np

__all__ = ["RngLike", "rows", "generator_for", "check_rng", "normal_rows", "uniform_rows"]

RngLike = Union[np.random.Generator, Sequence[np.random.Generator]]


def check_rng(rng, n: int) -> None:
    """ValueError (one sentence) unless ``rng`` is a Generator or a sequence of ``n`` Generators."""
    if isinstance(rng, np.random.Generator):
        return
    try:
        k = len(rng)
    except TypeError:
        raise ValueError(f"rng must be a numpy Generator or a sequence of Generators, got {type(rng).__name__}") \
            from None
    if k != n:
        raise ValueError(f"one generator per table is needed: {n} tables, {k} generators")
    for g in rng:
        if not isinstance(g, np.random.Generator):
            raise ValueError(f"rng must hold numpy Generators, got a {type(g).__name__}")


def generator_for(rng: RngLike, row: int) -> np.random.Generator:
    """The generator row ``row`` draws from: ``rng`` itself when it is one
    Generator (the rows then draw in table order), else ``rng[row]``."""
    return rng if isinstance(rng, np.random.Generator) else rng[row]


def rows(rng, n: int) -> list[np.random.Generator] | None:
    """The per-table generators of ``rng`` (a sequence of n), or None for one Generator."""
    check_rng(rng, n)
    return None if isinstance(rng, np.random.Generator) else list(rng)


def normal_rows(rng, k: int, n: int) -> np.ndarray:
    """(k, n) standard normals: ``rng.standard_normal((k, n))`` for one
    Generator, else column i drawn from table i's generator."""
    gens = rows(rng, n)
    if gens is None:
        return rng.standard_normal((k, n))
    return np.stack([g.standard_normal(k) for g in gens], axis=1).reshape(k, n)


def uniform_rows(rng, low: float, high: float, n: int) -> np.ndarray:
    """(n,) uniforms on [low, high), one per table (as ``normal_rows``)."""
    gens = rows(rng, n)
    if gens is None:
        return rng.uniform(low, high, n)
    return np.array([g.uniform(low, high) for g in gens], dtype=np.float64)
