"""One execution-noise model (issue 18 item 2): every player's rank spread comes from
``agents.noise``, so changing the cue-angle sigma there changes every player's, and every
player draws its shot noise in one layout (``noise.standard_normals``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.agents import load_player, noise
from cuelearn.agents.network.exploration import Exploration


def _spreads() -> dict[str, float]:
    """The cue-angle spread (rad) each kind of player plays or plans with, at rank 2."""
    expert = load_player("expert:rank=2")
    planner = load_player("planner:rank=2")
    taught = load_player("taught:rank=2")
    return {"expert": expert.noise.sigma_angle, "planner": planner.noise.sigma_angle,
            "planner_search": planner.planner.sigma_phi, "network": Exploration(rank=2.0, explore=0.0).sigmas()[1],
            "taught_play": taught.exploration.sigmas()[1], "taught_lookahead": taught.lookahead_spread()}


def test_the_cue_angle_sigma_is_read_in_one_place(monkeypatch):
    before = _spreads()
    assert all(math.isclose(v, 2 * noise.SIGMA_PHI) for v in before.values()), before
    monkeypatch.setattr(noise, "SIGMA_PHI", 3 * noise.SIGMA_PHI)
    after = _spreads()
    assert after == pytest.approx({k: 3 * v for k, v in before.items()}), (before, after)


def _generators(kind: str, n: int):
    return np.random.default_rng(9) if kind == "one" else [np.random.default_rng([9, i]) for i in range(n)]


@pytest.mark.parametrize("kind", ["one", "per-table"])
def test_exploration_and_execution_noise_draw_in_one_layout(kind):
    """A network's exploration at confidence 1 plays exactly the execution noise of its rank: the same
    normals (``noise.standard_normals``) moving the shot the same way (``noise.played_power_angle``)."""
    B = 5
    power, angle = np.linspace(0.1, 0.9, B), np.linspace(0.0, 6.0, B)
    explored = Exploration(rank=3.0, explore=0.0).sample(power, angle, _generators(kind, B))
    executed = noise.ExecutionNoise(3.0).perturb(_generators(kind, B), power, angle)[:2]
    np.testing.assert_array_equal(explored[0], executed[0])
    np.testing.assert_array_equal(explored[1], executed[1])


def test_the_layout_one_generator_draws_k_by_n_and_one_per_table_draws_its_row():
    z = noise.standard_normals(np.random.default_rng(4), 3, 5)
    np.testing.assert_array_equal(z, np.random.default_rng(4).standard_normal((5, 3)).T)
    z = noise.standard_normals(_generators("per-table", 3), 3, 5)
    np.testing.assert_array_equal(z[2], np.random.default_rng([9, 2]).standard_normal(5))
